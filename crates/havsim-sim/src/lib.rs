//! havsim-sim
