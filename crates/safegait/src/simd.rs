//! The widest vector instructions the CPU has, chosen at run time, for the hot loops (the
//! planner's scans and the active-set solver).
//!
//! A build for generic x86-64 may only use SSE2, two `f64` per instruction. Compiling the
//! whole crate for AVX2 (`-C target-cpu`) would make the binaries refuse to start on older
//! CPUs; instead [`dispatch`] runs a closure inside a function compiled with AVX2 when the
//! CPU reports it, so the same binary uses four lanes where it can and two where it cannot.
//! Helpers the closure calls get the wider instructions when they are inlined into it, so
//! the hot ones are `#[inline(always)]`.
//!
//! Results do not depend on the path taken: Rust never fuses `a * b + c` into one rounding
//! and never reorders floating-point sums, so both paths compute every value with the same
//! operations in the same order, bit for bit (`dispatch_is_bit_identical` checks it).
//!
//! This is the crate's only `unsafe`: calling a `#[target_feature]` function is unsafe
//! because running it on a CPU without the feature is undefined; the call is guarded by the
//! run-time check of exactly the features it enables.
#![allow(unsafe_code)]

/// A piece of hot code to run through [`dispatch`]. Its `run` must be `#[inline(always)]`:
/// that is what compiles its body into the AVX2 function (a closure would stay a separate
/// function, compiled for the baseline).
pub trait Kernel {
    /// What the code returns.
    type Output;
    /// The code.
    fn run(self) -> Self::Output;
}

/// Run `k`, compiled for AVX2 when the CPU has it (see the module documentation).
#[inline(always)]
pub fn dispatch<K: Kernel>(k: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: `avx512` only enables AVX-512F, which the CPU has just been found to have.
            return unsafe { avx512(k) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: `avx2` only enables AVX2, which the CPU has just been found to have.
            return unsafe { avx2(k) };
        }
    }
    k.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn avx512<K: Kernel>(k: K) -> K::Output {
    k.run()
}

/// Run `k` for the baseline instructions, whatever the CPU (for tests and benchmarks).
#[inline(always)]
pub fn baseline<K: Kernel>(k: K) -> K::Output {
    k.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn avx2<K: Kernel>(k: K) -> K::Output {
    k.run()
}

/// Whether [`dispatch`] takes the AVX2 path on this CPU.
pub fn wide_lanes() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
