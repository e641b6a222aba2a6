//! havsim-model
