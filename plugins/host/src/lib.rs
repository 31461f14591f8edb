//! Loads facekit content-source plugins (libloading) as FapSource values.
