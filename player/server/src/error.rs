//! The server's errors: [`ServeError`] stops the server (it cannot listen,
//! the folder is missing); [`RequestError`] ends one request with an HTTP
//! status and a short message, and the server goes on.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Why the server cannot start or go on.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The address cannot be bound (in use, not this machine's, no right).
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The served folder (or the web player's folder) cannot be read.
    #[error("{}: {source}", .path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// The served path is not a folder.
    #[error("{}: not a folder", .path.display())]
    NotAFolder {
        /// The path given.
        path: PathBuf,
    },
    /// A limit of [`crate::Limits`] that cannot work (zero connections, a
    /// zero timeout).
    #[error("invalid limit: {0}")]
    Limit(&'static str),
    /// Accepting connections failed for good.
    #[error("accepting connections failed: {0}")]
    Accept(std::io::Error),
    /// The tokio runtime cannot start (no threads to be had).
    #[error("cannot start the server's runtime: {0}")]
    Runtime(std::io::Error),
}

/// Why one request fails: each variant is one HTTP status
/// ([`RequestError::status`]); the message is what the client reads.
/// Messages never quote more than a short, escaped piece of the request.
#[derive(Debug, thiserror::Error)]
pub enum RequestError {
    /// Not HTTP/1.x, a bad request line or header, bad percent-encoding.
    #[error("malformed request: {0}")]
    Malformed(String),
    /// The request line and headers are longer than the limit.
    #[error("the request head is over {limit} bytes")]
    HeadTooLarge {
        /// `Limits::max_head_bytes`.
        limit: usize,
    },
    /// The body is longer than the limit (by its Content-Length).
    #[error("the request body is over {limit} bytes")]
    BodyTooLarge {
        /// `Limits::max_body_bytes`.
        limit: usize,
    },
    /// A body without a Content-Length (chunked request bodies are not
    /// taken: a bound is known before anything is read).
    #[error("a request body needs a Content-Length")]
    LengthRequired,
    /// The request did not arrive in time (a client sending a byte now and
    /// then holds a connection no longer than this).
    #[error("the request did not arrive within {} s", .0.as_secs_f64())]
    Timeout(Duration),
    /// Nothing is served at this path.
    #[error("{0}: not found")]
    NotFound(String),
    /// The path exists but not for this method.
    #[error("{method} is not allowed on {path}")]
    MethodNotAllowed {
        /// The request's method.
        method: String,
        /// The request's path.
        path: String,
    },
    /// A path that leaves the served folder, a plugin that is not allowed,
    /// a Host header that is not this loopback server.
    #[error("{0}")]
    Forbidden(String),
    /// The request is well-formed HTTP but its content is wrong (bad JSON,
    /// an unknown format, a voice name with odd characters).
    #[error("{0}")]
    BadInput(String),
    /// The text to say is longer than the limit.
    #[error("the text is {chars} characters, over the limit of {limit}")]
    TextTooLong {
        /// Characters in the request's text.
        chars: usize,
        /// `Limits::max_text_chars`.
        limit: usize,
    },
    /// Too many streams or connections at once.
    #[error("busy: {limit} {what} at once already")]
    Busy {
        /// `connections` or `streams`.
        what: &'static str,
        /// The limit.
        limit: usize,
    },
    /// A source the request needs is not installed (the espeak plugin).
    #[error("{0}")]
    Unavailable(String),
    /// The source failed while streaming, or could not start.
    #[error("{0}")]
    Source(String),
}

impl RequestError {
    /// The HTTP status this error is answered with.
    pub fn status(&self) -> u16 {
        match self {
            RequestError::Malformed(_) | RequestError::BadInput(_) => 400,
            RequestError::Forbidden(_) => 403,
            RequestError::NotFound(_) => 404,
            RequestError::MethodNotAllowed { .. } => 405,
            RequestError::Timeout(_) => 408,
            RequestError::LengthRequired => 411,
            RequestError::BodyTooLarge { .. } | RequestError::TextTooLong { .. } => 413,
            RequestError::HeadTooLarge { .. } => 431,
            RequestError::Source(_) => 500,
            RequestError::Busy { .. } | RequestError::Unavailable(_) => 503,
        }
    }
}

/// `text` for a message: at most 80 characters, control characters
/// escaped (the rule of `mpeg4_fap::quote`).
pub(crate) fn quote(text: &str) -> String {
    mpeg4_fap::quote::quote(text)
}
