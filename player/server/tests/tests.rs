//! facekit-server over real sockets.
