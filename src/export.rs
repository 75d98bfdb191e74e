//! Encoders: bytes out, no files (`[output.formats]`).
//!
//! ```
//! let sim = chalk::Simulation::new(&chalk::Scene::paper()).unwrap();
//! let png = chalk::export::png(&sim.board_raster());
//! assert_eq!(&png[1..4], b"PNG");
//! ```

use crate::model::Raster;
use crate::num::vec::Vec3;

/// Encode a raster as an 8-bit RGB PNG.
pub fn png(r: &Raster) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, r.width as u32, r.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().expect("PNG header to memory");
        w.write_image_data(&r.rgb).expect("PNG data to memory");
    }
    out
}

/// Encode points as an ASCII PLY point cloud.
pub fn ply_points(points: &[Vec3]) -> String {
    let mut s = format!(
        "ply\nformat ascii 1.0\ncomment chalk particles, world frame, metres\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nend_header\n",
        points.len()
    );
    for p in points {
        s.push_str(&format!("{:?} {:?} {:?}\n", p.x, p.y, p.z));
    }
    s
}
