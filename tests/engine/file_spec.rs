//! `format/SPEC.md` and `src/layout.rs` say the same thing: the record tables of the
//! spec are parsed and laid against the Rust types' sizes and field offsets, and the
//! section-kind table against `SectionKind`.

use ropebsp::file::SectionKind;
use ropebsp::layout::*;
use std::collections::BTreeMap;
use std::mem::{offset_of, size_of};

/// A record as the spec gives it: its size, and (field, offset, size) rows.
type Record = (usize, Vec<(String, usize, usize)>);

fn spec() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/format/SPEC.md")).unwrap()
}

/// The cells of a table row, trimmed.
fn cells(line: &str) -> Vec<String> {
    line.trim().trim_matches('|').split('|').map(|c| c.trim().to_string()).collect()
}

/// Every `### `Name` (N bytes)` heading with the field rows of the table after it.
fn records(spec: &str) -> BTreeMap<String, Record> {
    let mut out = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in spec.lines() {
        if let Some(h) = line.strip_prefix("### `") {
            let (name, rest) = h.split_once('`').unwrap();
            let size =
                rest.trim().trim_start_matches('(').split_whitespace().next().unwrap().parse().unwrap();
            out.insert(name.to_string(), (size, Vec::new()));
            current = Some(name.to_string());
        } else if line.starts_with("## ") {
            current = None;
        } else if let Some(name) = &current
            && line.starts_with("| ")
        {
            let c = cells(line);
            if let (Ok(offset), Ok(size)) = (c[0].parse(), c[1].parse()) {
                out.get_mut(name).unwrap().1.push((c[3].clone(), offset, size));
            }
        }
    }
    out
}

fn size_of_field<T, F>(_: fn(&T) -> &F) -> usize {
    size_of::<F>()
}

/// The record of a Rust type: its size and, per field, offset and size.
macro_rules! record {
    ($t:ty { $($f:ident),* }) => {
        (size_of::<$t>(), vec![$((stringify!($f).to_string(), offset_of!($t, $f), size_of_field(|x: &$t| &x.$f))),*])
    };
}

#[test]
fn record_tables_match_layout() {
    let spec = records(&spec());
    let rust: BTreeMap<&str, Record> = BTreeMap::from([
        (
            "FileHeader",
            record!(FileHeader {
                magic,
                major,
                minor,
                endian,
                flags,
                section_count,
                file_length,
                header_crc,
                reserved
            }),
        ),
        (
            "SectionEntry",
            record!(SectionEntry { kind, element_size, count, offset, length, checksum, reserved }),
        ),
        ("TreeRecord", record!(TreeRecord { bounds, rope_mode, background })),
        ("PackedAabb", record!(PackedAabb { min, max })),
        ("Node", record!(Node { split, bits })),
        ("Leaf", record!(Leaf { first, count })),
        ("Rope", (size_of::<Rope>(), vec![("value".to_string(), 0, size_of::<u32>())])),
        ("Triangle", record!(Triangle { v })),
        ("TriangleBlock", record!(TriangleBlock { v0, e1, e2 })),
        ("Polygon", record!(Polygon { normal, offset, first, count })),
        ("Sphere", record!(Sphere { center, radius })),
        ("Cone", record!(Cone { base, base_radius, apex, apex_radius })),
        ("Material", record!(Material { color, kd, ks, shine, transmittance, ior })),
        ("Light", record!(Light { position, color })),
        ("Camera", record!(Camera { from, at, up, angle, resolution })),
        (
            "BuildRecord",
            record!(BuildRecord {
                method,
                termination,
                cost_traversal,
                cost_intersection,
                cost_parent,
                max_depth,
                primitives,
                leaf_size,
                tool,
                grid_resolution,
                grid_density
            }),
        ),
        ("GridHeader", record!(GridHeader { min, max, resolution, cell_size })),
    ]);
    assert_eq!(spec.keys().map(String::as_str).collect::<Vec<_>>(), rust.keys().copied().collect::<Vec<_>>());
    for (name, want) in &rust {
        assert_eq!(&spec[*name], want, "{name}: SPEC.md against layout.rs");
        let (size, fields) = want;
        assert_eq!(fields.iter().map(|f| f.2).sum::<usize>(), *size, "{name} has padding");
    }
}

#[test]
fn section_kinds_match() {
    let spec = spec();
    let table = spec.split("## Section kinds").nth(1).unwrap().split("\n\n").nth(1).unwrap();
    let mut seen = Vec::new();
    for line in table.lines().skip(2) {
        let c = cells(line);
        let kind = SectionKind(c[0].parse().unwrap());
        seen.push(kind);
        assert!(kind.name().starts_with(&c[1]), "kind {}: {} against {}", kind.0, kind.name(), c[1]);
        assert_eq!(kind.element_size(), c[3].parse().ok(), "element size of kind {}", kind.0);
    }
    for k in SectionKind::KNOWN {
        assert!(seen.contains(&k), "kind {} ({}) is not in SPEC.md", k.0, k.name());
    }
    for (k, size) in [
        (SectionKind::GRID_HEADER, size_of::<GridHeader>()),
        (SectionKind::GRID_CELL_STARTS, size_of::<u32>()),
        (SectionKind::GRID_CELL_REFS, size_of::<u32>()),
    ] {
        assert!(SectionKind::KNOWN.contains(&k), "kind {} is read", k.0);
        assert_eq!(k.element_size(), Some(size), "kind {}", k.0);
    }
    assert!(spec.contains(&format!("`2^{}` cells", ropebsp::build::grid::MAX_CELLS.trailing_zeros())));
}

#[test]
fn checksum_is_crc32c_as_specified() {
    assert!(spec().contains("`123456789` is `0xE3069283`"));
    assert_eq!(crc32c::crc32c(b"123456789"), 0xE306_9283);
    // The golden files' checksums, computed as the spec says.
    for name in ["golden.bsp", "golden-grid.bsp"] {
        let bytes = std::fs::read(format!("{}/format/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap());
        let table_end = 64 + 40 * u32_at(20) as usize;
        let mut head = bytes[..table_end].to_vec();
        head[32..36].fill(0);
        assert_eq!(crc32c::crc32c(&head), u32_at(32), "{name}: header_crc");
        for e in (64..table_end).step_by(40) {
            let (offset, length) = (u64_at(e + 16) as usize, u64_at(e + 24) as usize);
            assert_eq!(offset % 64, 0);
            let crc = crc32c::crc32c(&bytes[offset..offset + length]);
            assert_eq!(crc, u32_at(e + 32), "{name}: kind {}", u32_at(e));
        }
    }
}
