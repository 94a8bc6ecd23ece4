//! The stand-in carries MuJoCo's soname, as the library it replaces.
fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libmujoco.so.3.17.0");
}
