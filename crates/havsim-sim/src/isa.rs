//! The instruction set a plan's kernel runs with, chosen once when planning.

use std::fmt;

/// An instruction set the modal kernel can use. Only detection constructs the SIMD ones, so
/// holding an `Isa` proves the CPU has it; kernels never detect while processing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Isa(Kind);

/// The instruction sets; private so that only detection makes the SIMD ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Kind {
    Scalar,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// The best instruction set this CPU has: AVX-512, else AVX2, else scalar.
    pub fn detect() -> Isa {
        Isa::avx512().or_else(Isa::avx2).unwrap_or_else(Isa::scalar)
    }

    /// Plain Rust, any CPU.
    pub fn scalar() -> Isa {
        Isa(Kind::Scalar)
    }

    /// AVX2 with FMA, if this CPU has them.
    pub fn avx2() -> Option<Isa> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Some(Isa(Kind::Avx2));
        }
        None
    }

    /// AVX-512F with AVX2 and FMA, if this CPU has them.
    pub fn avx512() -> Option<Isa> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
        {
            return Some(Isa(Kind::Avx512));
        }
        None
    }

    /// Every instruction set this CPU has, scalar first.
    pub fn available() -> Vec<Isa> {
        std::iter::once(Isa::scalar())
            .chain(Isa::avx2())
            .chain(Isa::avx512())
            .collect()
    }

    /// `scalar`, `avx2` or `avx512`.
    pub fn as_str(self) -> &'static str {
        match self.0 {
            Kind::Scalar => "scalar",
            #[cfg(target_arch = "x86_64")]
            Kind::Avx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            Kind::Avx512 => "avx512",
        }
    }

    /// Which kernel build to run (for the kernels' dispatch).
    pub(crate) fn kind(self) -> Kind {
        self.0
    }
}

impl fmt::Display for Isa {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
