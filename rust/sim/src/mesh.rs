//! Vertices of collision meshes (STL binary/ASCII, Wavefront OBJ), for convex hulls.
//! The humanoid uses primitives only; this exists so a URDF with meshes still loads.

use nalgebra::Vector3;

/// Reads the vertices of `path` (`file://` prefix allowed), scaled component-wise.
pub fn load_vertices(path: &str, scale: &Vector3<f64>) -> Result<Vec<Vector3<f64>>, String> {
    let path = path.strip_prefix("file://").unwrap_or(path);
    if path.starts_with("package://") {
        return Err("package:// URIs are not resolved; give a file path".into());
    }
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read: {e}"))?;
    let lower = path.to_ascii_lowercase();
    let pts = if lower.ends_with(".obj") {
        obj(&String::from_utf8_lossy(&bytes))?
    } else if lower.ends_with(".stl") {
        if bytes.starts_with(b"solid") && String::from_utf8_lossy(&bytes).contains("vertex") {
            ascii_stl(&String::from_utf8_lossy(&bytes))?
        } else {
            binary_stl(&bytes)?
        }
    } else {
        return Err("unsupported mesh format (supported: .stl, .obj)".into());
    };
    if pts.len() < 4 {
        return Err(format!("only {} vertices", pts.len()));
    }
    Ok(pts.into_iter().map(|p| p.component_mul(scale)).collect())
}

fn parse3<'a>(mut it: impl Iterator<Item = &'a str>) -> Result<Vector3<f64>, String> {
    let mut v = [0.0; 3];
    for x in &mut v {
        *x = it.next().ok_or("short vertex line")?.parse::<f64>().map_err(|e| e.to_string())?;
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn obj(text: &str) -> Result<Vec<Vector3<f64>>, String> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("v "))
        .map(|rest| parse3(rest.split_whitespace()))
        .collect()
}

fn ascii_stl(text: &str) -> Result<Vec<Vector3<f64>>, String> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("vertex"))
        .map(|rest| parse3(rest.split_whitespace()))
        .collect()
}

fn binary_stl(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    if bytes.len() < 84 {
        return Err("truncated binary STL".into());
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    if bytes.len() < 84 + 50 * n {
        return Err("truncated binary STL".into());
    }
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
    let mut out = Vec::with_capacity(3 * n);
    for t in 0..n {
        let base = 84 + 50 * t + 12;
        for k in 0..3 {
            let o = base + 12 * k;
            out.push(Vector3::new(f(o), f(o + 4), f(o + 8)));
        }
    }
    Ok(out)
}
