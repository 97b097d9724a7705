//! The MXCSR flush-to-zero and denormals-are-zero flags Embree asks for.

/// Sets the MXCSR flush-to-zero and denormals-are-zero flags for its lifetime.
pub(super) struct FlushDenormals {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    saved: u32,
}

impl FlushDenormals {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    pub(super) fn set() -> Self {
        /// FTZ (bit 15) and DAZ (bit 6).
        const FTZ_DAZ: u32 = 0x8040;
        let saved = get();
        put(saved | FTZ_DAZ);
        FlushDenormals { saved }
    }

    #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
    pub(super) fn set() -> Self {
        FlushDenormals {}
    }
}

#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
impl Drop for FlushDenormals {
    fn drop(&mut self) {
        put(self.saved);
    }
}

/// The SSE control register.
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
pub(super) fn get() -> u32 {
    let mut value = 0u32;
    // SAFETY: stores the SSE control register into a local.
    unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut value, options(nostack, preserves_flags)) };
    value
}

#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
fn put(value: u32) {
    // SAFETY: loads the SSE control register; only rounding and denormal handling
    // bits change meaning, and the caller restores them.
    unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &value, options(nostack, readonly, preserves_flags)) };
}
