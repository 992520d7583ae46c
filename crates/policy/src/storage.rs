//! Reading a candle CPU tensor's values inside a custom op (the fused networks' ops and the
//! event loss take their inputs and parameters as plain contiguous `f32` slices).

use candle_core::{CpuStorage, Layout};

/// The values of an `f32` tensor given to a custom op; `what` names it if it is not
/// contiguous.
pub(crate) fn contiguous<'a>(
    s: &'a CpuStorage,
    l: &Layout,
    what: &str,
) -> candle_core::Result<&'a [f32]> {
    let data = s.as_slice::<f32>()?;
    l.contiguous_offsets()
        .map(|(from, to)| &data[from..to])
        .ok_or_else(|| candle_core::Error::Msg(format!("{what} must be contiguous")))
}
