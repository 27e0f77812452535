//! Reading and writing full OctoMap data: `.ot` files and the `data` of an
//! `octomap_msgs/Octomap` message, with every check done before OctoMap
//! sees the bytes.
//!
//! OctoMap's `readData` trusts its input: on truncated data it reads
//! uninitialised child bits and may recurse without bound. So the stream's
//! structure is validated here first — each node is a 4-byte float
//! log-odds and one byte of child-presence bits, depth first, at most 16
//! levels — and only a stream that ends exactly where its tree does is
//! handed over.

use crate::error::{OctomapError, Result};
use crate::tree::OcTree;
use nbv_octomap_sys as sys;
use std::path::Path;

/// OctoMap trees are 16 levels deep.
const TREE_DEPTH: usize = 16;
const FULL_HEADER: &str = "# Octomap OcTree file";
const BINARY_HEADER: &str = "# Octomap OcTree binary file";

/// Checks a full-data stream and returns its node count.
pub fn validate_full_data(data: &[u8]) -> Result<usize> {
    read_full_data(data, |_, _| {}, |_, _| {})
}

/// Reads a full-data stream node by node, checking its structure: `node`
/// gets each node's log-odds and child bits in stream order (depth first),
/// `closed` each inner node's index with the index of the first node after
/// its subtree. Returns the node count.
pub(crate) fn read_full_data(
    data: &[u8],
    mut node: impl FnMut(f32, u8),
    mut closed: impl FnMut(usize, usize),
) -> Result<usize> {
    let mut pos = 0usize;
    let mut nodes = 0usize;
    // Stack of (depth, remaining children to read, index) for the inner
    // nodes being read.
    let mut stack: Vec<(usize, u32, usize)> = Vec::with_capacity(TREE_DEPTH + 1);
    let mut depth = 0usize;
    loop {
        // Read one node at `depth`.
        let Some(chunk) = data.get(pos..pos + 5) else {
            return Err(OctomapError::Truncated(format!(
                "the data ends inside node {} (byte {} of {}); the tree is incomplete",
                nodes + 1,
                data.len(),
                pos + 5
            )));
        };
        let value = f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
        if !value.is_finite() {
            return Err(OctomapError::Corrupt(format!(
                "node {} has log-odds {value}",
                nodes + 1
            )));
        }
        let children = u32::from(chunk[4]).count_ones();
        if children > 0 && depth >= TREE_DEPTH {
            return Err(OctomapError::Corrupt(format!(
                "node {} has children below the tree's {TREE_DEPTH} levels",
                nodes + 1
            )));
        }
        node(value, chunk[4]);
        pos += 5;
        nodes += 1;
        if children > 0 {
            stack.push((depth, children, nodes - 1));
            depth += 1;
            continue;
        }
        // A leaf: climb until a parent still has children to read.
        loop {
            match stack.last_mut() {
                None => {
                    if pos != data.len() {
                        return Err(OctomapError::Corrupt(format!(
                            "{} bytes follow the end of the tree",
                            data.len() - pos
                        )));
                    }
                    return Ok(nodes);
                }
                Some((d, remaining, index)) => {
                    *remaining -= 1;
                    if *remaining > 0 {
                        depth = *d + 1;
                        break;
                    }
                    closed(*index, nodes);
                    stack.pop();
                }
            }
        }
    }
}

/// The header of an `.ot` file.
#[derive(Debug, Clone, PartialEq)]
pub struct OtHeader {
    pub id: String,
    pub size: usize,
    pub resolution: f64,
}

/// Splits an `.ot` file into header and data.
pub fn parse_ot(bytes: &[u8]) -> Result<(OtHeader, &[u8])> {
    let line_end = |from: usize| {
        bytes[from..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|i| from + i)
    };
    let first_end = line_end(0).ok_or_else(|| OctomapError::Truncated("no header line".into()))?;
    let first = String::from_utf8_lossy(&bytes[..first_end]);
    if first.starts_with(BINARY_HEADER) {
        return Err(OctomapError::BinaryMap);
    }
    if !first.starts_with(FULL_HEADER) {
        return Err(OctomapError::Corrupt(format!(
            "not an OctoMap file: first line `{}`",
            first.chars().take(60).collect::<String>()
        )));
    }
    let (mut id, mut size, mut res) = (None, None, None);
    let mut pos = first_end + 1;
    loop {
        let end = line_end(pos).ok_or_else(|| {
            OctomapError::Truncated("the header ends before its `data` line".into())
        })?;
        let line = String::from_utf8_lossy(&bytes[pos..end]).trim().to_owned();
        pos = end + 1;
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        let mut words = line.split_whitespace();
        match (words.next(), words.next()) {
            (Some("data"), None) => break,
            (Some("id"), Some(v)) => id = Some(v.to_owned()),
            (Some("size"), Some(v)) => {
                size = Some(
                    v.parse::<usize>()
                        .map_err(|_| OctomapError::Corrupt(format!("bad size `{v}`")))?,
                )
            }
            (Some("res"), Some(v)) => {
                res = Some(
                    v.parse::<f64>()
                        .map_err(|_| OctomapError::Corrupt(format!("bad res `{v}`")))?,
                )
            }
            _ => {
                return Err(OctomapError::Corrupt(format!(
                    "unexpected header line `{line}`"
                )))
            }
        }
    }
    let header = OtHeader {
        id: id.ok_or_else(|| OctomapError::Corrupt("header has no id".into()))?,
        size: size.ok_or_else(|| OctomapError::Corrupt("header has no size".into()))?,
        resolution: res.ok_or_else(|| OctomapError::Corrupt("header has no res".into()))?,
    };
    Ok((header, &bytes[pos..]))
}

fn check_resolution(resolution: f64, expected: Option<f64>) -> Result<()> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(OctomapError::Resolution(format!(
            "resolution {resolution} is not a positive number"
        )));
    }
    if let Some(e) = expected {
        if (resolution - e).abs() > 1e-6 * e.max(1.0) {
            return Err(OctomapError::Resolution(format!(
                "the map has resolution {resolution} m, the planner expects {e} m"
            )));
        }
    }
    Ok(())
}

impl OcTree {
    /// A tree from validated full data.
    fn from_full_data(resolution: f64, data: &[u8]) -> Result<Self> {
        validate_full_data_or_empty(data)?;
        if data.is_empty() {
            return OcTree::new(resolution);
        }
        // SAFETY: the bytes were validated as one complete tree.
        let raw = unsafe { sys::nbv_octree_read_full_data(resolution, data.as_ptr(), data.len()) };
        let mut t = OcTree::from_raw(raw)?;
        // The stream carries no sensor model: apply the paper's.
        t.set_sensor_model(&crate::tree::SensorModel::default())?;
        Ok(t)
    }

    /// A tree from an `octomap_msgs/Octomap` message's fields. `expected`
    /// is the resolution the caller plans at, if it insists on one.
    pub fn from_message(
        id: &str,
        resolution: f64,
        binary: bool,
        data: &[u8],
        expected: Option<f64>,
    ) -> Result<Self> {
        check_message(id, resolution, binary, expected)?;
        Self::from_full_data(resolution, data)
    }

    /// A tree from the bytes of an `.ot` file.
    pub fn from_ot_bytes(bytes: &[u8], expected: Option<f64>) -> Result<Self> {
        let (header, data) = ot_data(bytes, expected)?;
        // from_full_data validates the data; its tree's size is the count.
        let tree = Self::from_full_data(header.resolution, data)?;
        check_size(&header, tree.size())?;
        Ok(tree)
    }

    /// Reads an `.ot` file (a `.bt` file is refused as a binary map).
    pub fn read_file(path: &Path, expected: Option<f64>) -> Result<Self> {
        Self::from_ot_bytes(&read_bytes(path)?, expected)
    }

    /// Writes an `.ot` file (`binary`: a `.bt` file instead).
    pub fn write_file(&mut self, path: &Path, binary: bool) -> Result<()> {
        let bytes = if binary {
            self.bt_bytes()?
        } else {
            self.ot_bytes()?
        };
        std::fs::write(path, bytes).map_err(|e| OctomapError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }
}

/// What a message must be before its data is read: full, an `OcTree`, at
/// a usable (or the `expected`) resolution.
pub(crate) fn check_message(
    id: &str,
    resolution: f64,
    binary: bool,
    expected: Option<f64>,
) -> Result<()> {
    if binary {
        return Err(OctomapError::BinaryMap);
    }
    if id != "OcTree" {
        return Err(OctomapError::UnsupportedTreeId(id.to_owned()));
    }
    check_resolution(resolution, expected)
}

/// An `.ot` file's header, checked as a message is, and its data.
pub(crate) fn ot_data(bytes: &[u8], expected: Option<f64>) -> Result<(OtHeader, &[u8])> {
    let (header, data) = parse_ot(bytes)?;
    if header.id != "OcTree" {
        return Err(OctomapError::UnsupportedTreeId(header.id));
    }
    check_resolution(header.resolution, expected)?;
    Ok((header, data))
}

/// The node count an `.ot` header states against the one its data holds.
pub(crate) fn check_size(header: &OtHeader, nodes: usize) -> Result<()> {
    if nodes != header.size {
        return Err(OctomapError::Corrupt(format!(
            "the header says {} nodes, the data holds {nodes}",
            header.size
        )));
    }
    Ok(())
}

pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| OctomapError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

fn validate_full_data_or_empty(data: &[u8]) -> Result<usize> {
    if data.is_empty() {
        Ok(0)
    } else {
        validate_full_data(data)
    }
}
