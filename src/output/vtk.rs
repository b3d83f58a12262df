//! VTK particle snapshots for ParaView: one XML UnstructuredGrid (`.vtu`, ASCII, full precision)
//! per snapshot with every particle field, and a `.pvd` collection that lists them with their
//! times. Each file is written atomically; the `.pvd` is rewritten after every snapshot, so a
//! killed run leaves a valid series of the snapshots it finished.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::write_text_atomic;
use crate::error::{Error, Result};
use crate::sph::Simulation;

/// Writes snapshots of a run into `dir/vtk/` and `dir/particles.pvd`.
pub struct VtkSeries {
    dir: PathBuf,
    entries: Vec<(f64, String)>,
}

impl VtkSeries {
    pub fn new(dir: &Path) -> Result<Self> {
        let vtk = dir.join("vtk");
        std::fs::create_dir_all(&vtk).map_err(|e| Error::io(&vtk, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            entries: Vec::new(),
        })
    }

    /// Writes the current state as the next snapshot.
    pub fn write(&mut self, sim: &Simulation) -> Result<()> {
        let name = format!("vtk/particles_{:05}.vtu", self.entries.len());
        write_text_atomic(&self.dir.join(&name), &vtu_text(sim))?;
        self.entries.push((sim.time, name));
        let mut pvd = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
        );
        for (t, file) in &self.entries {
            let _ = writeln!(
                pvd,
                "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{file}\"/>"
            );
        }
        pvd.push_str("</Collection>\n</VTKFile>\n");
        write_text_atomic(&self.dir.join("particles.pvd"), &pvd)
    }
}

fn data_array(out: &mut String, ty: &str, name: &str, components: usize, values: &[String]) {
    let _ = writeln!(
        out,
        "<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"ascii\">"
    );
    for chunk in values.chunks(6 * components) {
        out.push_str(&chunk.join(" "));
        out.push('\n');
    }
    out.push_str("</DataArray>\n");
}

/// The `.vtu` text of the current state. Floats use Rust's shortest round-trip form, so reading
/// them back gives the same values.
pub fn vtu_text(sim: &Simulation) -> String {
    let p = &sim.particles();
    let n = p.len();
    let f = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>();
    let mut out = String::with_capacity(n * 200);
    let _ = writeln!(
        out,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    out.push_str("<PointData>\n");
    data_array(
        &mut out,
        "UInt32",
        "id",
        1,
        &p.id.iter().map(|v| v.to_string()).collect::<Vec<_>>(),
    );
    data_array(
        &mut out,
        "UInt8",
        "fluid",
        1,
        &p.fluid
            .iter()
            .map(|&v| (v as u8).to_string())
            .collect::<Vec<_>>(),
    );
    let velocity: Vec<String> = (0..n)
        .flat_map(|i| {
            [
                format!("{:?}", p.vx[i]),
                format!("{:?}", p.vy[i]),
                "0".into(),
            ]
        })
        .collect();
    data_array(&mut out, "Float64", "velocity", 3, &velocity);
    data_array(&mut out, "Float64", "density", 1, &f(&p.rho));
    data_array(&mut out, "Float64", "pressure", 1, &f(&p.p));
    data_array(&mut out, "Float64", "div", 1, &f(&p.div));
    data_array(&mut out, "Float64", "integral", 1, &f(&p.integral));
    out.push_str("</PointData>\n<Points>\n");
    let points: Vec<String> = (0..n)
        .flat_map(|i| [format!("{:?}", p.x[i]), format!("{:?}", p.y[i]), "0".into()])
        .collect();
    data_array(&mut out, "Float64", "Points", 3, &points);
    out.push_str("</Points>\n<Cells>\n");
    let ids: Vec<String> = (0..n).map(|i| i.to_string()).collect();
    data_array(&mut out, "Int64", "connectivity", 1, &ids);
    let offsets: Vec<String> = (1..=n).map(|i| i.to_string()).collect();
    data_array(&mut out, "Int64", "offsets", 1, &offsets);
    data_array(&mut out, "UInt8", "types", 1, &vec!["1".to_string(); n]);
    out.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    out
}

/// Reads the named ASCII `DataArray`s of a `.vtu` written by [`vtu_text`], as numbers.
pub fn read_vtu_arrays(text: &str) -> Vec<(String, Vec<f64>)> {
    let mut arrays = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find("<DataArray") {
        let tag_end = match rest[start..].find('>') {
            Some(k) => start + k,
            None => break,
        };
        let tag = &rest[start..tag_end];
        let name = tag
            .split("Name=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .unwrap_or("")
            .to_string();
        let body_end = match rest[tag_end..].find("</DataArray>") {
            Some(k) => tag_end + k,
            None => break,
        };
        let values = rest[tag_end + 1..body_end]
            .split_whitespace()
            .filter_map(|v| v.parse::<f64>().ok())
            .collect();
        arrays.push((name, values));
        rest = &rest[body_end..];
    }
    arrays
}
