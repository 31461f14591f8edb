//! VRML97 and X3D classic-encoding parser with a lossless syntax tree, typed fields and writers.
