//! havsim-signal
