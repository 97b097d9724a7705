//! The header and the section table of a `.bsp` file (`format/SPEC.md`,
//! "Header" and "Section table"): read and checked before any section is.

use super::open::Ranges;
use super::{
    ENDIAN_MARK, ENTRY_LEN, FileError, HEADER_LEN, KNOWN_REQUIRED_FLAGS, MAGIC, REQUIRED_FLAGS, Section,
    SectionKind, VERSION_MAJOR,
};
use crate::aligned::ALIGN;
use crate::layout::{FileHeader, SectionEntry};
use zerocopy::FromBytes;

/// The CRC32C of the header (with its checksum field read as zero) and the table.
pub(super) fn header_crc(header_and_table: &[u8]) -> u32 {
    let crc = crc32c::crc32c(&header_and_table[..32]);
    let crc = crc32c::crc32c_append(crc, &[0; 4]);
    crc32c::crc32c_append(crc, &header_and_table[36..])
}

/// Reads and checks the header and the section table: every section inside the
/// file, on a 64-byte boundary, after the table and the section before it.
pub(super) fn read_table(bytes: &[u8]) -> Result<(FileHeader, Ranges), FileError> {
    let available = bytes.len() as u64;
    let truncated = |section, needed| FileError::Truncated { section, needed, available };
    let Ok((header, _)) = FileHeader::read_from_prefix(bytes) else {
        return Err(truncated(Section::Header, HEADER_LEN as u64));
    };
    if header.magic != MAGIC {
        return Err(FileError::Magic { found: header.magic });
    }
    if header.endian != ENDIAN_MARK {
        return Err(FileError::Endian { found: header.endian });
    }
    if header.major != VERSION_MAJOR {
        return Err(FileError::Version { expected: VERSION_MAJOR, found: header.major });
    }
    if header.flags & REQUIRED_FLAGS & !KNOWN_REQUIRED_FLAGS != 0 {
        return Err(FileError::Flags { flags: header.flags });
    }
    if !(bytes.as_ptr() as usize).is_multiple_of(ALIGN) {
        return Err(FileError::Misaligned { section: Section::Header, offset: bytes.as_ptr() as u64 });
    }
    let table_end = HEADER_LEN as u64 + header.section_count as u64 * ENTRY_LEN as u64;
    if table_end > available {
        return Err(truncated(Section::Table, table_end));
    }
    let mut ranges = Ranges::default();
    let mut end = table_end;
    let table = &bytes[HEADER_LEN..table_end as usize];
    for (i, raw) in table.chunks_exact(ENTRY_LEN).enumerate() {
        let Ok(e) = SectionEntry::read_from_bytes(raw) else {
            return Err(truncated(Section::Table, table_end));
        };
        let kind = SectionKind(e.kind);
        let section = Section::Data(kind);
        let entry = (HEADER_LEN + i * ENTRY_LEN) as u64;
        if let Some(size) = kind.element_size()
            && size as u64 != e.element_size as u64
        {
            return Err(FileError::ElementSize {
                section,
                expected: size as u64,
                found: e.element_size as u64,
            });
        }
        if e.count.checked_mul(e.element_size as u64) != Some(e.length) {
            let message =
                format!("length {} is not {} elements of {} bytes", e.length, e.count, e.element_size);
            return Err(FileError::value(Section::Table, entry, message));
        }
        if e.offset % ALIGN as u64 != 0 {
            return Err(FileError::Misaligned { section, offset: e.offset });
        }
        if e.offset < end {
            let message =
                format!("{section} at offset {} overlaps what comes before it (up to {end})", e.offset);
            return Err(FileError::value(Section::Table, entry, message));
        }
        end = e.offset.checked_add(e.length).ok_or_else(|| truncated(section, u64::MAX))?;
        if end > available {
            return Err(truncated(section, end));
        }
        if let Some(slot) = kind.slot() {
            if ranges[slot].is_some() {
                return Err(FileError::Duplicate { section });
            }
            ranges[slot] = Some(e.offset as usize..end as usize);
        }
    }
    if header.file_length != available || end != available {
        let message = format!(
            "the header gives the file length {}, the sections end at {end}, the file has {available} bytes",
            header.file_length
        );
        return Err(FileError::value(Section::Header, 24, message));
    }
    Ok((header, ranges))
}
