//! havsim
