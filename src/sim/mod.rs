//! The built-in TriFinger two-block world on rapier3d (see docs/simulator.md).
