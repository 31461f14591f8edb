//! fap-behaviour's tests: idle life, the mixer, the SMIL-Agent subset.

mod life;
mod mix;
mod smil;
