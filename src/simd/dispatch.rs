//! Which vector unit the hot loops run on: the kernel path, chosen once per process, and the
//! one helper, [`dispatch`], that compiles a computation once per path and calls the chosen
//! copy.
//!
//! Every path does the same element-wise IEEE arithmetic (add, subtract, multiply, divide,
//! square root, fused multiply-add, sign flip), so the path changes the speed, never the bits:
//! tables from a cluster of mixed nodes merge exactly. `GYROMC_KERNEL=portable|avx2|avx512`
//! forces a path (to compare them, or to rule one out); without it the best the CPU has is
//! taken.
//!
//! | path | instructions | block type the body computes in |
//! |---|---|---|
//! | `portable` | the build's baseline (SSE2 on x86-64) | [`Lanes`] |
//! | `avx2` | AVX2 and FMA | [`Lanes`] (the compiler vectorises its loops) |
//! | `avx512` | AVX-512 F, DQ, VL with AVX2 and FMA | one AVX-512 register per value |
//!
//! The AVX-512 type's operations are the instructions themselves, which fault on a CPU
//! without them. Its values are made only inside [`dispatch`]'s AVX-512 copy, which is called
//! only with an [`Avx512`] token, and the token is made only by [`Avx512::detect`] after the CPU
//! was found to have the features; the type is private to this module, so no other code can
//! name it to make one.

use super::lanes::{Lanes, Real};
use std::sync::OnceLock;

/// The environment variable that forces a kernel path.
pub const KERNEL_ENV: &str = "GYROMC_KERNEL";

/// A kernel path: which instructions the hot loops are compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelPath {
    /// The build's baseline instructions (SSE2 on x86-64), on any CPU.
    Portable,
    /// AVX2 and FMA.
    Avx2,
    /// AVX-512 (F, DQ, VL) with AVX2 and FMA.
    Avx512,
}

impl KernelPath {
    /// Every path, from the most portable to the widest.
    pub const ALL: [KernelPath; 3] = [KernelPath::Portable, KernelPath::Avx2, KernelPath::Avx512];

    /// The name `GYROMC_KERNEL` takes.
    pub fn name(self) -> &'static str {
        match self {
            KernelPath::Portable => "portable",
            KernelPath::Avx2 => "avx2",
            KernelPath::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the path.
    pub fn supported(self) -> bool {
        match self {
            KernelPath::Portable => true,
            KernelPath::Avx2 => Avx2::detect().is_some(),
            KernelPath::Avx512 => Avx512::detect().is_some(),
        }
    }

    /// The widest path this CPU can run.
    pub fn best() -> KernelPath {
        *Self::ALL
            .iter()
            .rev()
            .find(|p| p.supported())
            .expect("portable runs anywhere")
    }

    /// The paths this CPU can run.
    pub fn supported_paths() -> Vec<KernelPath> {
        Self::ALL.into_iter().filter(|p| p.supported()).collect()
    }
}

impl std::fmt::Display for KernelPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `GYROMC_KERNEL` names no path, or one this CPU cannot run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KernelPathError {
    #[error("{KERNEL_ENV} = {0:?} is not a kernel path: expected portable, avx2 or avx512")]
    Unknown(String),
    #[error(
        "{KERNEL_ENV} = {path}: this CPU does not have the instructions for it (it can run: {})",
        KernelPath::supported_paths().iter().map(|p| p.name()).collect::<Vec<_>>().join(", ")
    )]
    Unsupported { path: KernelPath },
}

/// The path `GYROMC_KERNEL` asks for (its value `requested`, None when unset or empty), or the
/// best this CPU has.
pub fn path_for(requested: Option<&str>) -> Result<KernelPath, KernelPathError> {
    let Some(name) = requested.map(str::trim).filter(|s| !s.is_empty()) else {
        return Ok(KernelPath::best());
    };
    let path = KernelPath::ALL
        .into_iter()
        .find(|p| p.name().eq_ignore_ascii_case(name))
        .ok_or_else(|| KernelPathError::Unknown(name.to_string()))?;
    if !path.supported() {
        return Err(KernelPathError::Unsupported { path });
    }
    Ok(path)
}

/// The path from the environment (`GYROMC_KERNEL`, else the best the CPU has): what the
/// program checks once at start, so a bad value is an error before any work.
pub fn path_from_env() -> Result<KernelPath, KernelPathError> {
    path_for(std::env::var(KERNEL_ENV).ok().as_deref())
}

/// The process's kernel path, read once. A bad `GYROMC_KERNEL` panics here with its message;
/// the command line checks [`path_from_env`] first and exits with it instead.
pub fn kernel_path() -> KernelPath {
    static PATH: OnceLock<KernelPath> = OnceLock::new();
    *PATH.get_or_init(|| path_from_env().unwrap_or_else(|e| panic!("{e}")))
}

/// Proof that this CPU has AVX2 and FMA: made only by [`Avx2::detect`].
#[derive(Debug, Clone, Copy)]
pub struct Avx2 {
    _detected: (),
}

impl Avx2 {
    /// The token when the CPU has AVX2 and FMA.
    pub fn detect() -> Option<Avx2> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Some(Avx2 { _detected: () });
        }
        None
    }
}

/// Proof that this CPU has AVX-512 F, DQ and VL, AVX2 and FMA: made only by
/// [`Avx512::detect`]; the AVX-512 block type exists only under it.
#[derive(Debug, Clone, Copy)]
pub struct Avx512 {
    _detected: (),
}

impl Avx512 {
    /// The token when the CPU has AVX-512 F, DQ and VL, AVX2 and FMA.
    pub fn detect() -> Option<Avx512> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && Avx2::detect().is_some()
        {
            return Some(Avx512 { _detected: () });
        }
        None
    }
}

/// A computation compiled once per kernel path. `run` is its body, generic over the block
/// type `T` the path computes in: [`Lanes`] on the portable and AVX2 paths, one AVX-512
/// register per value on the AVX-512 path. A body that works on `f64` or slices ignores `T`.
///
/// Mark `run` `#[inline(always)]`: the body is then compiled inside each path's copy, with
/// that path's instructions. Closures the body defines are compiled apart from it, without the
/// path's instructions (unless the compiler inlines them): keep arithmetic on `T` out of them.
pub trait PerPath {
    /// What the computation returns.
    type Output;
    /// The body.
    fn run<T: Real>(self) -> Self::Output;
}

/// `body` run on the process's kernel path ([`kernel_path`]).
#[inline]
pub fn dispatch<K: PerPath>(body: K) -> K::Output {
    dispatch_on(kernel_path(), body)
}

/// `body` run on `path`. Panics when the CPU cannot run `path` (only [`dispatch`]'s path, or
/// one of [`KernelPath::supported_paths`], is safe to pass).
#[inline]
pub fn dispatch_on<K: PerPath>(path: KernelPath, body: K) -> K::Output {
    match path {
        KernelPath::Portable => body.run::<Lanes>(),
        KernelPath::Avx2 => on_avx2(
            Avx2::detect().expect("the AVX2 path on a CPU without it"),
            body,
        ),
        KernelPath::Avx512 => on_avx512(
            Avx512::detect().expect("the AVX-512 path on a CPU without it"),
            body,
        ),
    }
}

#[cfg(target_arch = "x86_64")]
#[inline]
fn on_avx2<K: PerPath>(_proof: Avx2, body: K) -> K::Output {
    #[target_feature(enable = "avx2,fma")]
    unsafe fn compiled<K: PerPath>(body: K) -> K::Output {
        body.run::<Lanes>()
    }
    // SAFETY: the token proves the CPU has AVX2 and FMA, the features `compiled` is built for.
    unsafe { compiled(body) }
}

#[cfg(target_arch = "x86_64")]
#[inline]
fn on_avx512<K: PerPath>(_proof: Avx512, body: K) -> K::Output {
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
    unsafe fn compiled<K: PerPath>(body: K) -> K::Output {
        body.run::<super::avx512::Lanes512>()
    }
    // SAFETY: the token proves the CPU has every feature `compiled` is built for, and the
    // AVX-512 block type's values are made only inside it (module docs).
    unsafe { compiled(body) }
}

/// Work a hot loop calls out of line (kept out of the loop so that the loop stays small), to be
/// compiled for the process's kernel path by [`at_path_width`]; `run` is `#[inline(always)]`
/// so that it is compiled inside the path's copy.
pub trait AtWidth {
    type Output;
    fn run(self) -> Self::Output;
}

/// `f` compiled for the process's kernel path and run: out-of-line work that would otherwise be
/// compiled for the build's baseline and run at its width. The same bits on every path
/// (module docs).
#[inline]
pub fn at_path_width<F: AtWidth>(f: F) -> F::Output {
    match kernel_path() {
        KernelPath::Portable => f.run(),
        KernelPath::Avx2 => with_avx2(
            Avx2::detect().expect("the AVX2 path on a CPU without it"),
            f,
        ),
        KernelPath::Avx512 => with_avx512(
            Avx512::detect().expect("the AVX-512 path on a CPU without it"),
            f,
        ),
    }
}

#[cfg(target_arch = "x86_64")]
#[inline]
fn with_avx2<F: AtWidth>(_proof: Avx2, f: F) -> F::Output {
    #[target_feature(enable = "avx2,fma")]
    unsafe fn compiled<F: AtWidth>(f: F) -> F::Output {
        f.run()
    }
    // SAFETY: the token proves the CPU has AVX2 and FMA, the features `compiled` is built for.
    unsafe { compiled(f) }
}

#[cfg(target_arch = "x86_64")]
#[inline]
fn with_avx512<F: AtWidth>(_proof: Avx512, f: F) -> F::Output {
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
    unsafe fn compiled<F: AtWidth>(f: F) -> F::Output {
        f.run()
    }
    // SAFETY: the token proves the CPU has every feature `compiled` is built for.
    unsafe { compiled(f) }
}

#[cfg(not(target_arch = "x86_64"))]
fn with_avx2<F: AtWidth>(_proof: Avx2, f: F) -> F::Output {
    f.run()
}

#[cfg(not(target_arch = "x86_64"))]
fn with_avx512<F: AtWidth>(_proof: Avx512, f: F) -> F::Output {
    f.run()
}

// Elsewhere no token can be made (`detect` returns None), so these are never called.
#[cfg(not(target_arch = "x86_64"))]
fn on_avx2<K: PerPath>(_proof: Avx2, body: K) -> K::Output {
    body.run::<Lanes>()
}

#[cfg(not(target_arch = "x86_64"))]
fn on_avx512<K: PerPath>(_proof: Avx512, body: K) -> K::Output {
    body.run::<Lanes>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gyromc_kernel_names_a_path_or_is_refused_with_the_paths_this_cpu_runs() {
        assert_eq!(path_for(None), Ok(KernelPath::best()));
        assert_eq!(path_for(Some("  ")), Ok(KernelPath::best()));
        assert_eq!(path_for(Some("portable")), Ok(KernelPath::Portable));
        assert_eq!(path_for(Some("AVX2")).is_ok(), KernelPath::Avx2.supported());
        let e = path_for(Some("sse9")).unwrap_err().to_string();
        assert!(
            e.contains("GYROMC_KERNEL") && e.contains("portable, avx2 or avx512"),
            "{e}"
        );
        for p in KernelPath::ALL.into_iter().filter(|p| !p.supported()) {
            let e = path_for(Some(p.name())).unwrap_err().to_string();
            assert!(e.contains("does not have") && e.contains("portable"), "{e}");
        }
    }

    /// A body that reports which block type it ran on, and sums in it.
    struct Which(f64);
    impl PerPath for Which {
        type Output = (usize, &'static str, f64);
        #[inline(always)]
        fn run<T: Real>(self) -> Self::Output {
            let v = T::splat(self.0)
                .mul_add(T::splat(3.0), T::splat(0.5))
                .sqrt();
            (T::N, std::any::type_name::<T>(), v.lane(T::N - 1))
        }
    }

    #[test]
    fn every_supported_path_runs_the_body_on_its_block_type_with_the_same_bits() {
        let expected = 2.0f64.mul_add(3.0, 0.5).sqrt();
        for p in KernelPath::supported_paths() {
            let (n, ty, v) = dispatch_on(p, Which(2.0));
            assert_eq!(n, super::super::lanes::LANES, "{p}");
            assert_eq!(v.to_bits(), expected.to_bits(), "{p}");
            assert_eq!(
                ty.ends_with("Lanes512"),
                p == KernelPath::Avx512,
                "{p}: {ty}"
            );
        }
    }
}
