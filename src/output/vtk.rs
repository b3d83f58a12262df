//! VTK particle snapshots for ParaView: one XML UnstructuredGrid (`.vtu`) per snapshot with every
//! particle field, and a `.pvd` collection that lists them with their times. The arrays are raw
//! little-endian bytes appended after the XML (`output.vtk_format = binary`, the default, as
//! ParaView writes them: each block a UInt64 byte count and the values) or text (`ascii`, Rust's
//! shortest round-trip form); either reads back to the same values. Each file is written
//! atomically; the `.pvd` is rewritten after every snapshot, so a killed run leaves a valid
//! series of the snapshots it finished.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::write_bytes_atomic;
use crate::config::VtkFormat;
use crate::error::{Error, Result};
use crate::sph::Simulation;

/// Writes snapshots of a run into `dir/vtk/` and `dir/particles.pvd`.
pub struct VtkSeries {
    dir: PathBuf,
    format: VtkFormat,
    entries: Vec<(f64, String)>,
}

impl VtkSeries {
    pub fn new(dir: &Path, format: VtkFormat) -> Result<Self> {
        let vtk = dir.join("vtk");
        std::fs::create_dir_all(&vtk).map_err(|e| Error::io(&vtk, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            format,
            entries: Vec::new(),
        })
    }

    /// Writes the current state as the next snapshot.
    pub fn write<const D: usize>(&mut self, sim: &Simulation<D>) -> Result<()> {
        let name = format!("vtk/particles_{:05}.vtu", self.entries.len());
        write_bytes_atomic(&self.dir.join(&name), &vtu(sim, self.format))?;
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
        write_bytes_atomic(&self.dir.join("particles.pvd"), pvd.as_bytes())
    }
}

/// One array of a snapshot: its VTK type, name, components and values.
struct Array {
    name: &'static str,
    components: usize,
    values: Values,
}

enum Values {
    UInt8(Vec<u8>),
    UInt32(Vec<u32>),
    Int32(Vec<i32>),
    Float64(Vec<f64>),
}

impl Values {
    fn vtk_type(&self) -> &'static str {
        match self {
            Values::UInt8(_) => "UInt8",
            Values::UInt32(_) => "UInt32",
            Values::Int32(_) => "Int32",
            Values::Float64(_) => "Float64",
        }
    }

    fn text(&self) -> Vec<String> {
        match self {
            Values::UInt8(v) => v.iter().map(u8::to_string).collect(),
            Values::UInt32(v) => v.iter().map(u32::to_string).collect(),
            Values::Int32(v) => v.iter().map(i32::to_string).collect(),
            Values::Float64(v) => v.iter().map(|x| format!("{x:?}")).collect(),
        }
    }

    fn bytes(&self) -> Vec<u8> {
        match self {
            Values::UInt8(v) => v.clone(),
            Values::UInt32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::Int32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            Values::Float64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }
}

/// The arrays of the current state, point data first, then the points and the cells (one
/// vertex a particle). In 2D, vectors get a zero third component (x, y up, 0): ParaView's
/// points are three-dimensional.
fn arrays<const D: usize>(sim: &Simulation<D>) -> (Vec<Array>, Vec<Array>, Vec<Array>) {
    let p = &sim.particles();
    let n = p.len();
    let xyz = |v: &[Vec<f64>; D]| {
        (0..n)
            .flat_map(|i| std::array::from_fn::<f64, 3, _>(|d| if d < D { v[d][i] } else { 0.0 }))
            .collect()
    };
    let array = |name, components, values| Array {
        name,
        components,
        values,
    };
    let point_data = vec![
        array("id", 1, Values::UInt32(p.id.clone())),
        array(
            "fluid",
            1,
            Values::UInt8(p.fluid.iter().map(|&f| f as u8).collect()),
        ),
        array("velocity", 3, Values::Float64(xyz(&p.vel))),
        array("density", 1, Values::Float64(p.rho.clone())),
        array("pressure", 1, Values::Float64(p.p.clone())),
        array("div", 1, Values::Float64(p.div.clone())),
        array("integral", 1, Values::Float64(p.integral.clone())),
    ];
    let points = vec![array("Points", 3, Values::Float64(xyz(&p.pos)))];
    let cells = vec![
        array("connectivity", 1, Values::Int32((0..n as i32).collect())),
        array("offsets", 1, Values::Int32((1..=n as i32).collect())),
        array("types", 1, Values::UInt8(vec![1; n])),
    ];
    (point_data, points, cells)
}

/// The `.vtu` file of the current state in `format`.
pub fn vtu<const D: usize>(sim: &Simulation<D>, format: VtkFormat) -> Vec<u8> {
    let n = sim.particles().len();
    let (point_data, points, cells) = arrays(sim);
    let mut xml = String::with_capacity(match format {
        VtkFormat::Ascii => n * 200,
        VtkFormat::Binary => 4096,
    });
    let mut appended: Vec<u8> = Vec::new();
    let _ = writeln!(
        xml,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    let mut section = |xml: &mut String, tag: &str, arrays: &[Array]| {
        let _ = writeln!(xml, "<{tag}>");
        for a in arrays {
            let head = format!(
                "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"",
                a.values.vtk_type(),
                a.name,
                a.components
            );
            match format {
                VtkFormat::Ascii => {
                    let _ = writeln!(xml, "{head} format=\"ascii\">");
                    for chunk in a.values.text().chunks(6 * a.components) {
                        xml.push_str(&chunk.join(" "));
                        xml.push('\n');
                    }
                    xml.push_str("</DataArray>\n");
                }
                VtkFormat::Binary => {
                    let offset = appended.len();
                    let _ = writeln!(xml, "{head} format=\"appended\" offset=\"{offset}\"/>");
                    let bytes = a.values.bytes();
                    appended.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
                    appended.extend_from_slice(&bytes);
                }
            }
        }
        let _ = writeln!(xml, "</{tag}>");
    };
    section(&mut xml, "PointData", &point_data);
    section(&mut xml, "Points", &points);
    section(&mut xml, "Cells", &cells);
    xml.push_str("</Piece>\n</UnstructuredGrid>\n");
    let mut out = xml.into_bytes();
    if format == VtkFormat::Binary {
        out.extend_from_slice(b"<AppendedData encoding=\"raw\">\n_");
        out.extend_from_slice(&appended);
        out.extend_from_slice(b"\n</AppendedData>\n");
    }
    out.extend_from_slice(b"</VTKFile>\n");
    out
}

/// Reads the named `DataArray`s of a `.vtu` written by [`vtu`], in either format, as numbers.
/// A file it cannot read (a torn appended block, an unknown type) is an error naming what.
pub fn read_vtu_arrays(file: &[u8]) -> std::result::Result<Vec<(String, Vec<f64>)>, String> {
    let marker = b"<AppendedData encoding=\"raw\">";
    let (xml_end, appended) = match file.windows(marker.len()).position(|w| w == marker) {
        Some(k) => {
            let underscore = file[k..]
                .iter()
                .position(|&b| b == b'_')
                .ok_or("an AppendedData section without its '_'")?;
            (k, Some(&file[k + underscore + 1..]))
        }
        None => (file.len(), None),
    };
    let text = std::str::from_utf8(&file[..xml_end]).map_err(|e| format!("the XML: {e}"))?;
    if appended.is_some() && !text.contains("header_type=\"UInt64\"") {
        return Err("appended blocks without header_type=\"UInt64\"".into());
    }
    let attribute = |tag: &str, name: &str| -> Option<String> {
        tag.split(&format!("{name}=\""))
            .nth(1)?
            .split('"')
            .next()
            .map(str::to_string)
    };
    let mut arrays = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find("<DataArray") {
        let tag_end = start
            + rest[start..]
                .find('>')
                .ok_or("a DataArray tag not closed")?;
        let tag = &rest[start..tag_end];
        let name = attribute(tag, "Name").unwrap_or_default();
        if attribute(tag, "format").as_deref() == Some("appended") {
            let appended = appended.ok_or_else(|| format!("{name}: appended, without data"))?;
            let offset: usize = attribute(tag, "offset")
                .and_then(|o| o.parse().ok())
                .ok_or_else(|| format!("{name}: no offset"))?;
            let block = appended
                .get(offset..offset + 8)
                .ok_or_else(|| format!("{name}: offset {offset} past the data"))?;
            let len = u64::from_le_bytes(block.try_into().expect("8 bytes")) as usize;
            let bytes = appended
                .get(offset + 8..offset + 8 + len)
                .ok_or_else(|| format!("{name}: {len} bytes past the data"))?;
            let ty = attribute(tag, "type").unwrap_or_default();
            let values: Vec<f64> = match ty.as_str() {
                "UInt8" => bytes.iter().map(|&b| b as f64).collect(),
                "UInt32" => bytes
                    .chunks_exact(4)
                    .map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes")) as f64)
                    .collect(),
                "Int32" => bytes
                    .chunks_exact(4)
                    .map(|c| i32::from_le_bytes(c.try_into().expect("4 bytes")) as f64)
                    .collect(),
                "Float64" => bytes
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                    .collect(),
                other => return Err(format!("{name}: type {other} not read")),
            };
            arrays.push((name, values));
            rest = &rest[tag_end..];
        } else {
            let body_end = tag_end
                + rest[tag_end..]
                    .find("</DataArray>")
                    .ok_or_else(|| format!("{name}: not closed"))?;
            let values = rest[tag_end + 1..body_end]
                .split_whitespace()
                .map(|v| v.parse::<f64>().map_err(|e| format!("{name}: {v}: {e}")))
                .collect::<std::result::Result<_, _>>()?;
            arrays.push((name, values));
            rest = &rest[body_end..];
        }
    }
    Ok(arrays)
}
