//! What the benches share.

/// A deterministic uniform stream on [−0.5, 0.5) (Marsaglia's xorshift32,
/// J. Stat. Softw. 8(14), 2003): every run times the same input.
pub struct Noise(u32);

impl Noise {
    pub fn new(seed: u32) -> Self {
        Self(seed)
    }

    pub fn next(&mut self) -> f32 {
        let s = &mut self.0;
        *s ^= *s << 13;
        *s ^= *s >> 17;
        *s ^= *s << 5;
        (*s as f32 / u32::MAX as f32) - 0.5
    }
}
