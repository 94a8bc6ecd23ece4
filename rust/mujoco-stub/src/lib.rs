//! A stand-in for `libmujoco.so.3.17.0`, loaded by the Python extension only when the
//! real library (from the `mujoco==3.17.0` wheel) cannot be found.
//!
//! The extension links MuJoCo dynamically, so without the library it would not load
//! at all, and the rapier engine would be lost with it. Its run path lists the real
//! library's directory first and this stand-in's second (see the Makefile's `build`).
//! The stand-in defines every MuJoCo symbol the extension imports; `mj_version`
//! returns 0, which `contactgym_sim::mujoco::load` checks before any other MuJoCo call
//! and reports as "MuJoCo is not installed". The other functions are never reached
//! that way; if one were, it aborts with a message instead of computing garbage.

use std::os::raw::c_int;

/// Version 0: no MuJoCo.
#[no_mangle]
pub extern "C" fn mj_version() -> c_int {
    0
}

fn missing(name: &str) -> ! {
    eprintln!("contactgym: {name} called, but libmujoco.so.3.17.0 is not installed (pip install mujoco==3.17.0, then make build)");
    std::process::abort()
}

macro_rules! absent {
    ($($name:ident),* $(,)?) => {
        $(
            #[no_mangle]
            pub extern "C" fn $name() {
                missing(stringify!($name))
            }
        )*
    };
}

// Every other MuJoCo symbol the extension imports (`nm -D --undefined-only` of
// `_core*.so`); `tests/test_mujoco_missing.py` loads the extension with this stand-in,
// so a symbol missing here fails that test.
absent!(
    mj_addBufferVFS,
    mj_contactForce,
    mj_defaultVFS,
    mj_deleteData,
    mj_deleteModel,
    mj_deleteVFS,
    mj_forward,
    mj_id2name,
    mj_kinematics,
    mj_loadXML,
    mj_makeData,
    mj_name2id,
    mj_resetData,
    mj_step,
    mju_getLogConfig,
    mju_setLogConfig,
    mju_setLogHandler,
);
