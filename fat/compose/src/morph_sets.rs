//! Morph-target sets baked from FATs (ARKit, Oculus).
