//! The widest vector instructions the CPU has, chosen at run time, for the hot loops (the
//! planner's scans and the active-set solver).
//!
//! A build for generic x86-64 may only use SSE2, two `f64` per instruction. Compiling the
//! whole crate for AVX2 (`-C target-cpu`) would make the binaries refuse to start on older
//! CPUs; instead [`dispatch`] runs a [`Kernel`] inside a function compiled for AVX-512 or
//! AVX2 when the CPU reports it, so the same binary uses eight or four lanes where it can
//! and two where it cannot. Helpers the kernel calls get the wider instructions when they
//! are inlined into it, so the hot ones are `#[inline(always)]`. Measured on the 2-core
//! Xeon VM of the README: AVX2 halves the instructions of the scans and the solver; AVX-512
//! makes the scans about 10 % faster again and the solver no faster.
//!
//! Results do not depend on the path taken: Rust never fuses `a * b + c` into one rounding
//! and never reorders floating-point sums, so both paths compute every value with the same
//! operations in the same order, bit for bit (the tests `qp::gi::tests::vector_width_does_not_change_the_bits`
//! and `plan::scan::tests::the_block_scan_matches_the_rows_time_by_time` check it).
//!
//! This is the crate's only `unsafe`: calling a `#[target_feature]` function is unsafe
//! because running it on a CPU without the feature is undefined; each call is guarded by the
//! run-time check of exactly the feature its function enables.
#![allow(unsafe_code)]

/// A piece of hot code to run through [`dispatch`]. Its `run` must be `#[inline(always)]`:
/// that is what compiles its body into the wide-vector function (a closure would stay a
/// separate function, compiled for the baseline).
pub trait Kernel {
    /// What the code returns.
    type Output;
    /// The code.
    fn run(self) -> Self::Output;
}

/// Run `k`, compiled for AVX-512 or AVX2 when the CPU has it (see the module documentation).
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

/// The instructions [`dispatch`] picks on this CPU: `"avx512"`, `"avx2"` or `"baseline"`
/// (reported by `safegait bench`).
pub fn path() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return "avx2";
        }
    }
    "baseline"
}
