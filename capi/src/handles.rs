//! The table of open files: a handle is a slot index with the slot's generation,
//! so that a closed handle, or one never handed out, is told from a live one.

use crate::rbsp_file;
use engine::BspFile;
use std::sync::{Arc, PoisonError, RwLock};

/// A slot: its generation, and the file while it is open.
struct Slot {
    generation: u32,
    file: Option<Arc<BspFile>>,
}

/// The slots, and the indices of the empty ones.
struct Table {
    slots: Vec<Slot>,
    free: Vec<u32>,
}

static TABLE: RwLock<Table> = RwLock::new(Table { slots: Vec::new(), free: Vec::new() });

/// The handle of slot `index` in its `generation`: never 0, as generations start at 1.
fn handle(index: u32, generation: u32) -> rbsp_file {
    (u64::from(generation) << 32) | u64::from(index)
}

/// Puts `file` in an empty slot and returns its handle.
pub(crate) fn insert(file: BspFile) -> rbsp_file {
    let mut table = TABLE.write().unwrap_or_else(PoisonError::into_inner);
    let file = Some(Arc::new(file));
    match table.free.pop() {
        Some(index) => {
            let slot = &mut table.slots[index as usize];
            slot.file = file;
            handle(index, slot.generation)
        }
        None => {
            let index = u32::try_from(table.slots.len()).expect("fewer than 2^32 files open at once");
            table.slots.push(Slot { generation: 1, file });
            handle(index, 1)
        }
    }
}

/// The file of a live handle.
pub(crate) fn get(h: rbsp_file) -> Option<Arc<BspFile>> {
    let table = TABLE.read().unwrap_or_else(PoisonError::into_inner);
    let slot = table.slots.get(h as u32 as usize)?;
    if u64::from(slot.generation) == h >> 32 { slot.file.clone() } else { None }
}

/// Closes a live handle: its slot's generation moves on, so the handle is never
/// valid again (until the generation wraps after 2^32 - 1 reuses of the slot).
/// Queries still running on the file keep it mapped until they return.
pub(crate) fn remove(h: rbsp_file) -> bool {
    let mut table = TABLE.write().unwrap_or_else(PoisonError::into_inner);
    let index = h as u32;
    let Some(slot) = table.slots.get_mut(index as usize) else { return false };
    if u64::from(slot.generation) != h >> 32 || slot.file.is_none() {
        return false;
    }
    // Drop the table's reference after the lock is released: unmapping can take a while.
    let file = slot.file.take();
    slot.generation = match slot.generation.wrapping_add(1) {
        0 => 1,
        g => g,
    };
    table.free.push(index);
    drop(table);
    drop(file);
    true
}
