//! A small writer of netCDF-3 files in the 64-bit-offset variant (CDF-2), after Unidata's "NetCDF
//! Classic and 64-bit Offset File Formats" specification (the BNF of `netcdf_file`): a header of
//! dimensions, global attributes and variables, each variable's data at its `begin` offset,
//! big-endian, padded to four bytes. No record dimension, no unlimited dimensions.
//!
//! Why our own: the one Rust crate that writes netCDF (`netcdf`) binds the C library (libnetcdf and
//! HDF5), which every build of the command line would then need; the classic format is small and
//! fixed, every netCDF reader reads it (libRadtran's `uvspec` through libnetcdf; netCDF4-python and
//! xarray in the tests — h5netcdf reads only the HDF5-based netCDF-4, not this), and this module is
//! some 200 lines.

use crate::ExportError;

/// An attribute's values.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Text(String),
    Int(Vec<i32>),
    Float(Vec<f32>),
    Double(Vec<f64>),
}

impl Value {
    fn type_code(&self) -> u32 {
        match self {
            Value::Text(_) => 2,
            Value::Int(_) => 4,
            Value::Float(_) => 5,
            Value::Double(_) => 6,
        }
    }
    fn len(&self) -> usize {
        match self {
            Value::Text(s) => s.len(),
            Value::Int(v) => v.len(),
            Value::Float(v) => v.len(),
            Value::Double(v) => v.len(),
        }
    }
    fn put(&self, out: &mut Vec<u8>) {
        match self {
            Value::Text(s) => out.extend_from_slice(s.as_bytes()),
            Value::Int(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Value::Float(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
            Value::Double(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_be_bytes())),
        }
        pad(out);
    }
}

/// A variable: name, dimension names, attributes, data (its type is the data's).
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub dims: Vec<String>,
    pub attrs: Vec<(String, Value)>,
    pub data: Value,
}

/// A whole file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct File {
    pub dims: Vec<(String, usize)>,
    pub attrs: Vec<(String, Value)>,
    pub vars: Vec<Variable>,
}

const NC_DIMENSION: u32 = 0x0A;
const NC_VARIABLE: u32 = 0x0B;
const NC_ATTRIBUTE: u32 = 0x0C;

fn pad(out: &mut Vec<u8>) {
    while out.len() % 4 != 0 {
        out.push(0);
    }
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_be_bytes());
}

fn put_name(out: &mut Vec<u8>, s: &str) {
    put_u32(out, s.len() as u32);
    out.extend_from_slice(s.as_bytes());
    pad(out);
}

fn put_attrs(out: &mut Vec<u8>, attrs: &[(String, Value)]) {
    if attrs.is_empty() {
        put_u32(out, 0);
        put_u32(out, 0);
        return;
    }
    put_u32(out, NC_ATTRIBUTE);
    put_u32(out, attrs.len() as u32);
    for (name, v) in attrs {
        put_name(out, name);
        put_u32(out, v.type_code());
        put_u32(out, v.len() as u32);
        v.put(out);
    }
}

impl File {
    /// The file's bytes; an error if a variable's data does not fill its dimensions, a dimension
    /// is unknown or zero, or a name is empty.
    pub fn to_bytes(&self) -> Result<Vec<u8>, ExportError> {
        let err = |m: String| Err(ExportError(format!("netCDF: {m}")));
        for (n, len) in &self.dims {
            if n.is_empty() || *len == 0 || *len > u32::MAX as usize {
                return err(format!("dimension {n:?} of length {len}"));
            }
        }
        let mut dimids = Vec::with_capacity(self.vars.len());
        for v in &self.vars {
            let mut ids = Vec::new();
            let mut count = 1usize;
            for d in &v.dims {
                let Some(i) = self.dims.iter().position(|(n, _)| n == d) else {
                    return err(format!("variable {} uses unknown dimension {d}", v.name));
                };
                ids.push(i as u32);
                count *= self.dims[i].1;
            }
            if matches!(v.data, Value::Text(_)) || v.data.len() != count {
                return err(format!(
                    "variable {} holds {} values for {count} places",
                    v.name,
                    v.data.len()
                ));
            }
            dimids.push(ids);
        }
        // The header, with the data offsets patched in once its length is known.
        let mut h = Vec::new();
        h.extend_from_slice(b"CDF\x02");
        put_u32(&mut h, 0); // numrecs
        put_u32(&mut h, NC_DIMENSION);
        put_u32(&mut h, self.dims.len() as u32);
        for (n, len) in &self.dims {
            put_name(&mut h, n);
            put_u32(&mut h, *len as u32);
        }
        put_attrs(&mut h, &self.attrs);
        if self.vars.is_empty() {
            put_u32(&mut h, 0);
            put_u32(&mut h, 0);
        } else {
            put_u32(&mut h, NC_VARIABLE);
            put_u32(&mut h, self.vars.len() as u32);
        }
        let mut begin_at = Vec::with_capacity(self.vars.len());
        let mut sizes = Vec::with_capacity(self.vars.len());
        for (v, ids) in self.vars.iter().zip(&dimids) {
            put_name(&mut h, &v.name);
            put_u32(&mut h, ids.len() as u32);
            ids.iter().for_each(|i| put_u32(&mut h, *i));
            put_attrs(&mut h, &v.attrs);
            put_u32(&mut h, v.data.type_code());
            let width = match v.data {
                Value::Double(_) => 8,
                _ => 4,
            };
            let size = (v.data.len() * width).div_ceil(4) * 4;
            put_u32(&mut h, size.min(u32::MAX as usize) as u32);
            sizes.push(size);
            begin_at.push(h.len());
            h.extend_from_slice(&0u64.to_be_bytes());
        }
        let mut offset = h.len() as u64;
        for (at, size) in begin_at.iter().zip(&sizes) {
            h[*at..*at + 8].copy_from_slice(&offset.to_be_bytes());
            offset += *size as u64;
        }
        for v in &self.vars {
            v.data.put(&mut h);
        }
        Ok(h)
    }
}
