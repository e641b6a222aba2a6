//! Per-site vibration metrics over a stream of blocks.
