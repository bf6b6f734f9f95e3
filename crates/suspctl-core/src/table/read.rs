//! Reading a table's header: each field checked in the order of the
//! layout, then the length and the checksum.

use super::{
    at, checksum, flag, payload_len, section, valve_len, Header, LawKind, TableError, TreeSize,
    ValveSize, HEADER, MAGIC, MAX_MEASUREMENTS, MAX_STATES, VERSION,
};
use crate::Mode;

/// The little-endian u32 at byte `at`.
fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Reads and validates the header of `bytes`, and checks length and checksum.
pub fn header(bytes: &[u8]) -> Result<Header, TableError> {
    let (float_bytes, kind) = format_of(bytes)?;
    let (n, measurements) = (
        usize::from(bytes[at::N]),
        usize::from(bytes[at::MEASUREMENTS]),
    );
    if n == 0 || n > MAX_STATES || measurements == 0 || measurements > MAX_MEASUREMENTS {
        return Err(TableError::BadDimensions);
    }
    let mode = Mode::from_code(bytes[at::MODE]).ok_or(TableError::BadDimensions)?;
    let regions = u32_at(bytes, at::REGIONS) as usize;
    let rows = u32_at(bytes, at::ROWS) as usize;
    let flags = u32_at(bytes, at::FLAGS);
    let has_tree = kind == LawKind::PiecewiseAffine;
    let axis = u32_at(bytes, at::AXIS) as usize;
    let tree = tree_size(bytes, flags, axis);
    check_reserved(bytes, flags, axis, has_tree, &tree)?;
    check_sizes(kind, n, regions, rows, &tree)?;
    let payload = u32_at(bytes, at::PAYLOAD) as usize;
    let fb = usize::from(float_bytes);
    let base = payload_len(fb, kind, n, measurements, regions, rows, tree);
    let valve = valve_size(bytes, base, mode)?;
    if payload != base + valve.map_or(0, |v| valve_len(fb, v)) {
        return Err(TableError::BadDimensions);
    }
    check_length_and_checksum(bytes, payload)?;
    Ok(Header {
        float_bytes,
        kind,
        n,
        measurements,
        mode,
        regions,
        rows,
        nested: flags & flag::NESTED != 0,
        symmetric: flags & flag::SYMMETRIC != 0,
        tree,
        valve,
        payload,
    })
}

/// The valve map's grid when byte 12 says the payload ends in one: its
/// `valve sizes`, read after the law's sections (`base` payload bytes),
/// within the caps, in a semiactive table (an active one commands a force).
fn valve_size(bytes: &[u8], base: usize, mode: Mode) -> Result<Option<ValveSize>, TableError> {
    if bytes[at::SECTIONS] & section::VALVE == 0 {
        return Ok(None);
    }
    let at = HEADER + base;
    if bytes.len() < at + 8 {
        return Err(TableError::Truncated);
    }
    let (nv, nc) = (u32_at(bytes, at) as usize, u32_at(bytes, at + 4) as usize);
    match ValveSize::new(nv, nc) {
        Some(size) if mode.is_semiactive() => Ok(Some(size)),
        _ => Err(TableError::BadDimensions),
    }
}

/// The float size and law kind of a table that is long enough, has the
/// magic bytes and is of this version.
fn format_of(bytes: &[u8]) -> Result<(u8, LawKind), TableError> {
    if bytes.len() < HEADER {
        return Err(TableError::Truncated);
    }
    if bytes[0..8] != MAGIC {
        return Err(TableError::BadMagic);
    }
    let version = u16::from_le_bytes([bytes[at::VERSION], bytes[at::VERSION + 1]]);
    if version != VERSION {
        return Err(TableError::UnsupportedVersion(version));
    }
    let float_bytes = bytes[at::FLOAT];
    if float_bytes != 4 && float_bytes != 8 {
        return Err(TableError::BadDimensions);
    }
    let kind = match bytes[at::KIND] {
        1 => LawKind::Polytopes,
        2 => LawKind::Ellipsoids,
        3 => LawKind::PiecewiseAffine,
        k => return Err(TableError::UnsupportedKind(k)),
    };
    Ok((float_bytes, kind))
}

/// The search tree's sizes as the header states them (checked later).
fn tree_size(bytes: &[u8], flags: u32, axis: usize) -> TreeSize {
    TreeSize {
        nodes: u32_at(bytes, at::NODES) as usize,
        leaves: u32_at(bytes, at::LEAVES) as usize,
        entries: u32_at(bytes, at::ENTRIES) as usize,
        hot: u32_at(bytes, at::HOT) as usize,
        hot_rows: u32_at(bytes, at::HOT_ROWS) as usize,
        hyperplanes: u32_at(bytes, at::HYPERPLANES) as usize,
        narrow: flags & flag::NARROW != 0,
        mirror: (flags & flag::MIRROR != 0).then_some(axis),
        laws: flags & flag::LAWS != 0,
    }
}

/// The sections byte's unknown bits, the flags and the tree fields a kind
/// does not use must be zero.
fn check_reserved(
    bytes: &[u8],
    flags: u32,
    axis: usize,
    has_tree: bool,
    tree: &TreeSize,
) -> Result<(), TableError> {
    // Bits 0-1 belong to kinds 1-2, bits 2-4 to kind 3; the axis is zero unless mirrored.
    let kind_flags = if has_tree {
        flag::NARROW | flag::MIRROR | flag::LAWS
    } else {
        flag::NESTED | flag::SYMMETRIC
    };
    let stray_axis = tree.mirror.is_none() && axis != 0;
    if bytes[at::SECTIONS] & !section::VALVE != 0
        || flags & !kind_flags != 0
        || stray_axis
        || (!has_tree && *tree != TreeSize::default())
    {
        return Err(TableError::Reserved);
    }
    Ok(())
}

/// The counts within their bounds, and the tree's consistent with the
/// regions, rows and states.
fn check_sizes(
    kind: LawKind,
    n: usize,
    regions: usize,
    rows: usize,
    tree: &TreeSize,
) -> Result<(), TableError> {
    let has_tree = kind == LawKind::PiecewiseAffine;
    // Bounds keep every size computation far from overflow on 32-bit targets.
    if regions == 0
        || regions > 1 << 20
        || rows > 1 << 22
        || (kind == LawKind::Ellipsoids && rows != 0)
    {
        return Err(TableError::BadDimensions);
    }
    if has_tree
        && (tree.leaves == 0
            || tree.nodes > 1 << 22
            || tree.leaves > 1 << 22
            || tree.entries > 1 << 24
            || tree.hot > regions
            || tree.hot_rows > rows)
    {
        return Err(TableError::BadDimensions);
    }
    if has_tree
        && (tree.hyperplanes == 0
            || tree.hyperplanes > 1 << 22
            || tree.mirror.is_some_and(|j| j >= n))
    {
        return Err(TableError::BadDimensions);
    }
    Ok(())
}

/// `bytes` exactly as long as the header and `payload`, and the stored
/// checksum the computed one.
fn check_length_and_checksum(bytes: &[u8], payload: usize) -> Result<(), TableError> {
    match bytes.len().cmp(&(HEADER + payload)) {
        core::cmp::Ordering::Less => return Err(TableError::Truncated),
        core::cmp::Ordering::Greater => return Err(TableError::TrailingBytes),
        core::cmp::Ordering::Equal => {}
    }
    let stored = u32_at(bytes, at::CRC);
    let computed = checksum(bytes);
    if stored != computed {
        return Err(TableError::Checksum { stored, computed });
    }
    Ok(())
}
