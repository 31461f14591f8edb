//! HTTP/1.1 at the edge: each request's head is read and checked here,
//! under its deadline and size bound, before hyper sees it (so that a
//! malformed, oversize or slow head gets the same JSON error as any other,
//! where hyper would answer an empty 400 or 431, or wait); then the bytes
//! read are handed to hyper as if unread ([`crate::conn`]).

use std::time::Duration;

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use tokio::io::AsyncReadExt;
use tokio::net::TcpStream;

use crate::Limits;
use crate::error::{RequestError, quote};

/// Headers a request may have (httparse needs the bound up front).
const MAX_HEADERS: usize = 48;

/// The request target, percent-decoded: what the handlers route on.
#[derive(Clone, Debug)]
pub(crate) struct Target {
    /// The path without the query.
    pub path: String,
    /// The query's `name=value` pairs.
    pub query: Vec<(String, String)>,
}

impl Target {
    /// The target of `uri`: only origin-form (`/path?query`).
    pub fn of(uri: &axum::http::Uri) -> Result<Target, RequestError> {
        let text = uri.path_and_query().map_or("", |p| p.as_str());
        if uri.scheme().is_some() || uri.authority().is_some() {
            return Err(RequestError::Malformed(format!(
                "the target {} is not a path",
                quote(&uri.to_string())
            )));
        }
        let (path, query) = split_target(text)?;
        Ok(Target { path, query })
    }

    pub fn query(&self, name: &str) -> Option<&str> {
        self.query
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }
}

/// Reads one request head (and whatever of its body came with it, up to
/// `max_head_bytes` in all) within `head_timeout` of the connection's
/// start, and checks it: HTTP/1.x, an origin-form target that decodes,
/// UTF-8 headers, at most [`MAX_HEADERS`], no Transfer-Encoding, one
/// Content-Length within `max_body_bytes`. `Ok(None)`: the client closed
/// before sending anything.
pub(crate) async fn read_head(
    stream: &mut TcpStream,
    limits: &Limits,
) -> Result<Option<Vec<u8>>, RequestError> {
    // One deadline for the whole head: a client sending a byte now and
    // then still meets it (the slowloris case).
    let deadline = tokio::time::Instant::now() + limits.head_timeout;
    let mut buf: Vec<u8> = Vec::with_capacity(1024);
    let mut chunk = [0u8; 4096];
    loop {
        if check_head(&buf, limits)? {
            return Ok(Some(buf));
        }
        if buf.len() >= limits.max_head_bytes {
            return Err(RequestError::HeadTooLarge {
                limit: limits.max_head_bytes,
            });
        }
        let room = (limits.max_head_bytes - buf.len()).min(chunk.len());
        let read = tokio::time::timeout_at(deadline, stream.read(&mut chunk[..room])).await;
        match read {
            Err(_) => return Err(RequestError::Timeout(limits.head_timeout)),
            Ok(Err(e)) => return Err(RequestError::Malformed(format!("reading failed: {e}"))),
            Ok(Ok(0)) if buf.is_empty() => return Ok(None),
            Ok(Ok(0)) => {
                return Err(RequestError::Malformed(
                    "the connection closed inside the request head".into(),
                ));
            }
            Ok(Ok(n)) => buf.extend_from_slice(&chunk[..n]),
        }
    }
}

/// Whether `buf` starts with a whole request head, checked; `false` while
/// it is still arriving.
fn check_head(buf: &[u8], limits: &Limits) -> Result<bool, RequestError> {
    let mut slots = [httparse::EMPTY_HEADER; MAX_HEADERS];
    let mut req = httparse::Request::new(&mut slots);
    match req.parse(buf) {
        Ok(httparse::Status::Complete(_)) => {}
        Ok(httparse::Status::Partial) => return Ok(false),
        Err(httparse::Error::TooManyHeaders) => {
            return Err(RequestError::HeadTooLarge {
                limit: limits.max_head_bytes,
            });
        }
        Err(e) => return Err(RequestError::Malformed(e.to_string())),
    }
    if req.version != Some(1) && req.version != Some(0) {
        return Err(RequestError::Malformed("not HTTP/1.x".into()));
    }
    split_target(req.path.unwrap_or(""))?;
    let mut length = None;
    for h in req.headers.iter() {
        let value = std::str::from_utf8(h.value).map_err(|_| {
            RequestError::Malformed(format!("header {} is not UTF-8", quote(h.name)))
        })?;
        if h.name.eq_ignore_ascii_case("transfer-encoding") {
            // Chunked request bodies are not taken: a bound is known
            // before anything is read.
            return Err(RequestError::LengthRequired);
        }
        if h.name.eq_ignore_ascii_case("content-length") {
            let value = value.trim();
            let n = value
                .parse::<u64>()
                .map_err(|_| RequestError::Malformed(format!("Content-Length {}", quote(value))))?;
            if length.is_some_and(|l| l != n) {
                return Err(RequestError::Malformed(
                    "two Content-Length headers that differ".into(),
                ));
            }
            length = Some(n);
        }
    }
    if length.unwrap_or(0) > limits.max_body_bytes as u64 {
        return Err(RequestError::BodyTooLarge {
            limit: limits.max_body_bytes,
        });
    }
    Ok(true)
}

/// The request target's path and query, percent-decoded. Only origin-form
/// targets (`/path?query`) are served.
fn split_target(target: &str) -> Result<(String, Vec<(String, String)>), RequestError> {
    if !target.starts_with('/') {
        return Err(RequestError::Malformed(format!(
            "the target {} is not a path",
            quote(target)
        )));
    }
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let path = percent_decode(path, false)?;
    let mut pairs = Vec::new();
    for part in query.split('&').filter(|p| !p.is_empty()) {
        let (n, v) = part.split_once('=').unwrap_or((part, ""));
        pairs.push((percent_decode(n, true)?, percent_decode(v, true)?));
    }
    Ok((path, pairs))
}

/// `%XX` decoded (and `+` as a space in a query). A decoded NUL or a result
/// that is not UTF-8 is refused.
pub(crate) fn percent_decode(text: &str, plus_is_space: bool) -> Result<String, RequestError> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'%' => {
                let hex = bytes
                    .get(i + 1..i + 3)
                    .and_then(|h| std::str::from_utf8(h).ok())
                    .and_then(|h| u8::from_str_radix(h, 16).ok())
                    .ok_or_else(|| {
                        RequestError::Malformed(format!("bad percent-encoding in {}", quote(text)))
                    })?;
                out.push(hex);
                i += 3;
            }
            b'+' if plus_is_space => {
                out.push(b' ');
                i += 1;
            }
            b => {
                out.push(b);
                i += 1;
            }
        }
    }
    if out.contains(&0) {
        return Err(RequestError::Malformed("a NUL in the target".into()));
    }
    String::from_utf8(out)
        .map_err(|_| RequestError::Malformed(format!("{} is not UTF-8", quote(text))))
}

fn reason(status: u16) -> &'static str {
    match status {
        101 => "Switching Protocols",
        200 => "OK",
        302 => "Found",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        411 => "Length Required",
        413 => "Content Too Large",
        431 => "Request Header Fields Too Large",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        _ => "Unknown",
    }
}

/// A whole error answer as bytes, for the edge, where hyper has not
/// started: the same JSON and headers as [`RequestError::into_response`].
pub(crate) fn error_bytes(e: &RequestError) -> Vec<u8> {
    let status = e.status();
    let body = error_json(e);
    let retry = if status == 503 {
        "Retry-After: 1\r\n"
    } else {
        ""
    };
    let mut out = format!(
        "HTTP/1.1 {status} {}\r\nContent-Type: application/json\r\nConnection: close\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n{retry}Content-Length: {}\r\n\r\n",
        reason(status),
        body.len()
    )
    .into_bytes();
    out.extend_from_slice(body.as_bytes());
    out
}

fn error_json(e: &RequestError) -> String {
    serde_json::json!({ "error": e.to_string(), "status": e.status() }).to_string()
}

/// An error as a small JSON answer: `{"error": "...", "status": N}` (503
/// with `Retry-After`).
impl IntoResponse for RequestError {
    fn into_response(self) -> Response {
        let status =
            StatusCode::from_u16(self.status()).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let mut r = (
            status,
            [(header::CONTENT_TYPE, "application/json")],
            error_json(&self),
        )
            .into_response();
        if status == StatusCode::SERVICE_UNAVAILABLE {
            r.headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        r
    }
}

/// The headers every answer carries: one request per connection, nothing
/// cached, no type sniffing (not on a 101, whose `Connection` is the
/// upgrade's).
pub(crate) fn finish_headers(r: &mut Response) {
    if r.status() == StatusCode::SWITCHING_PROTOCOLS {
        return;
    }
    let h = r.headers_mut();
    h.insert(header::CONNECTION, HeaderValue::from_static("close"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
}

/// How long an edge error answer may take to write.
pub(crate) const EDGE_WRITE_TIMEOUT: Duration = Duration::from_secs(1);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_are_decoded_and_nul_is_refused() {
        let (p, q) = split_target("/faces/a%20b.wrl?x=1&y=a+b").unwrap();
        assert_eq!(p, "/faces/a b.wrl");
        assert_eq!(
            q,
            vec![("x".into(), "1".into()), ("y".into(), "a b".into())]
        );
        assert!(split_target("/a%00b").is_err());
        assert!(split_target("/a%zz").is_err());
        assert!(split_target("/a%2").is_err());
        assert!(split_target("http://x/").is_err());
        assert!(split_target("/%ff%fe").is_err());
    }
}
