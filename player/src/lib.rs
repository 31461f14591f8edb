//! The MPEG-4 Facial Animation Player engine: blending, deformation, transforms, timeline, renderer and glTF output.
