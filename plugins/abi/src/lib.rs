//! The C ABI of facekit content-source plugins.
