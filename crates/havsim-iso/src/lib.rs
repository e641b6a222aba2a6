//! havsim-iso
