//! The numeric kernels under the forces: the corrected profile's eight-lane arithmetic
//! (`lanes`: one implementation over a plain array, AVX2 and AVX-512, chosen at run time),
//! the corrected social force's pair loop on it (`social_lanes`), its `f32` lanes for the
//! crowd settings' single-precision pairs (`lanes32`), and the bit-exact
//! profile's vectorised pair loop (`social_exact_lanes`) with the C library's `exp` and
//! `atan2` reproduced lane by lane (`exact_lanes`) from double-double tables
//! (`double_double`). The forces themselves are in `crate::forces`; these files hold all of
//! the crate's `unsafe` (intrinsics and their run-time dispatch, each with its SAFETY note).

pub(crate) mod double_double;
pub(crate) mod exact_lanes;
pub(crate) mod lanes;
pub(crate) mod lanes32;
pub(crate) mod obstacle_lanes;
pub(crate) mod social_exact_lanes;
pub(crate) mod social_lanes;
pub(crate) mod social_lanes32;

/// Crowds of more than this many agents are worked on in chunks of this many on rayon's
/// pool (the crowd settings' pair loop, the cell search, the walls): the chunks are fixed
/// ranges of agents, never a share of the threads, so results are the same on any number
/// of threads. A crowd of at most this many is one chunk, worked on by the calling thread.
pub(crate) const CHUNK: usize = 512;

/// Whether a crowd of `n` agents is worked on in parallel: more than [`CHUNK`] agents, and
/// more than one thread in rayon's pool (with one, the same chunks on the calling thread).
pub(crate) fn parallel(n: usize) -> bool {
    n > CHUNK && rayon::current_num_threads() > 1
}

/// `work(first, chunk)` on `out` in chunks of [`CHUNK`] (`first` the index of the chunk's
/// first element), in parallel when [`parallel`]: for per-agent loops, whose every agent's
/// result is its own.
pub(crate) fn chunked<T: Send>(out: &mut [T], work: impl Fn(usize, &mut [T]) + Sync) {
    use rayon::prelude::*;
    if parallel(out.len()) {
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, xs)| work(c * CHUNK, xs));
    } else {
        work(0, out);
    }
}

/// [`chunked`] over two outputs of one length.
pub(crate) fn chunked2<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    work: impl Fn(usize, &mut [A], &mut [B]) + Sync,
) {
    use rayon::prelude::*;
    debug_assert_eq!(a.len(), b.len());
    if parallel(a.len()) {
        a.par_chunks_mut(CHUNK)
            .zip(b.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (a, b))| work(c * CHUNK, a, b));
    } else {
        work(0, a, b);
    }
}
