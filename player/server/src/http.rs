//! HTTP/1.1 on a blocking socket: one request per connection, its head and
//! body read under a deadline and a size bound, answers whole
//! (`Content-Length`) or chunked as they are produced.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use crate::Limits;
use crate::error::{RequestError, quote};

/// Headers a request may have (httparse needs the bound up front).
const MAX_HEADERS: usize = 48;

/// One request, checked at the edge: method and path known, the body read
/// whole and within its bound.
#[derive(Debug)]
pub(crate) struct Request {
    pub method: String,
    /// The path, percent-decoded, without the query.
    pub path: String,
    /// The query's `name=value` pairs, percent-decoded.
    pub query: Vec<(String, String)>,
    /// Header names in lower case.
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
    /// Bytes that came after the head and body (a WebSocket client's first
    /// frame, sent early).
    pub rest: Vec<u8>,
}

impl Request {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    pub fn query(&self, name: &str) -> Option<&str> {
        self.query
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }
}

/// Reads one request. `Ok(None)`: the client closed before sending anything.
pub(crate) fn read_request(
    stream: &mut TcpStream,
    limits: &Limits,
) -> Result<Option<Request>, RequestError> {
    let started = Instant::now();
    let deadline = started + limits.head_timeout;
    let mut buf: Vec<u8> = Vec::with_capacity(1024);
    let mut chunk = [0u8; 4096];
    let head_len;
    let (method, target, headers) = loop {
        let mut slots = [httparse::EMPTY_HEADER; MAX_HEADERS];
        let mut req = httparse::Request::new(&mut slots);
        match req.parse(&buf) {
            Ok(httparse::Status::Complete(len)) => {
                head_len = len;
                if req.version != Some(1) && req.version != Some(0) {
                    return Err(RequestError::Malformed("not HTTP/1.x".into()));
                }
                let method = req.method.unwrap_or("").to_string();
                let target = req.path.unwrap_or("").to_string();
                let mut headers = Vec::with_capacity(req.headers.len());
                for h in req.headers.iter() {
                    let value = std::str::from_utf8(h.value).map_err(|_| {
                        RequestError::Malformed(format!("header {} is not UTF-8", quote(h.name)))
                    })?;
                    headers.push((h.name.to_ascii_lowercase(), value.trim().to_string()));
                }
                break (method, target, headers);
            }
            Ok(httparse::Status::Partial) => {}
            Err(httparse::Error::TooManyHeaders) => {
                return Err(RequestError::HeadTooLarge {
                    limit: limits.max_head_bytes,
                });
            }
            Err(e) => return Err(RequestError::Malformed(e.to_string())),
        }
        if buf.len() >= limits.max_head_bytes {
            return Err(RequestError::HeadTooLarge {
                limit: limits.max_head_bytes,
            });
        }
        let room = (limits.max_head_bytes - buf.len()).min(chunk.len());
        match read_some(stream, &mut chunk[..room], deadline, limits)? {
            0 if buf.is_empty() => return Ok(None),
            0 => {
                return Err(RequestError::Malformed(
                    "the connection closed inside the request head".into(),
                ));
            }
            n => buf.extend_from_slice(&chunk[..n]),
        }
    };
    if headers
        .iter()
        .any(|(n, v)| n == "transfer-encoding" && !v.eq_ignore_ascii_case("identity"))
    {
        return Err(RequestError::LengthRequired);
    }
    let length = match headers.iter().find(|(n, _)| n == "content-length") {
        Some((_, v)) => v
            .parse::<u64>()
            .map_err(|_| RequestError::Malformed(format!("Content-Length {}", quote(v))))?,
        None => 0,
    };
    if length > limits.max_body_bytes as u64 {
        return Err(RequestError::BodyTooLarge {
            limit: limits.max_body_bytes,
        });
    }
    let length = length as usize;
    let mut body = buf.split_off(head_len);
    let rest = if body.len() > length {
        body.split_off(length)
    } else {
        Vec::new()
    };
    // The body has a deadline of its own, counted from the end of the head.
    let deadline = Instant::now() + limits.head_timeout;
    while body.len() < length {
        let want = (length - body.len()).min(chunk.len());
        match read_some(stream, &mut chunk[..want], deadline, limits)? {
            0 => {
                return Err(RequestError::Malformed(format!(
                    "the connection closed after {} of {length} body bytes",
                    body.len()
                )));
            }
            n => body.extend_from_slice(&chunk[..n]),
        }
    }
    let (path, query) = split_target(&target)?;
    Ok(Some(Request {
        method,
        path,
        query,
        headers,
        body,
        rest,
    }))
}

/// One read before `deadline`: a client that sends a byte now and then
/// still meets the deadline (the slowloris case).
fn read_some(
    stream: &mut TcpStream,
    into: &mut [u8],
    deadline: Instant,
    limits: &Limits,
) -> Result<usize, RequestError> {
    loop {
        let now = Instant::now();
        if now >= deadline {
            return Err(RequestError::Timeout(limits.head_timeout));
        }
        let wait = (deadline - now).min(limits.io_timeout);
        // A zero timeout means "block forever" to the system.
        let _ = stream.set_read_timeout(Some(wait.max(Duration::from_millis(1))));
        match stream.read(into) {
            Ok(n) => return Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock
                        | io::ErrorKind::TimedOut
                        | io::ErrorKind::Interrupted
                ) =>
            {
                continue;
            }
            Err(e) => return Err(RequestError::Malformed(format!("reading failed: {e}"))),
        }
    }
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

/// The headers every answer carries: one request per connection, nothing
/// cached, no type sniffing.
fn head(status: u16, content_type: &str, extra: &[(&str, &str)]) -> String {
    let mut h = format!(
        "HTTP/1.1 {status} {}\r\nContent-Type: {content_type}\r\nConnection: close\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n",
        reason(status)
    );
    for (n, v) in extra {
        h.push_str(n);
        h.push_str(": ");
        h.push_str(v);
        h.push_str("\r\n");
    }
    h
}

/// Writes a whole answer.
pub(crate) fn respond(
    out: &mut impl Write,
    status: u16,
    content_type: &str,
    extra: &[(&str, &str)],
    body: &[u8],
) -> io::Result<()> {
    let mut h = head(status, content_type, extra);
    h.push_str(&format!("Content-Length: {}\r\n\r\n", body.len()));
    out.write_all(h.as_bytes())?;
    out.write_all(body)?;
    out.flush()
}

/// Writes an error as a small JSON answer: `{"error": "...", "status": N}`.
pub(crate) fn respond_error(out: &mut impl Write, e: &RequestError) -> io::Result<()> {
    let status = e.status();
    let body = serde_json::json!({ "error": e.to_string(), "status": status }).to_string();
    let retry = [("Retry-After", "1")];
    let extra: &[(&str, &str)] = if status == 503 { &retry } else { &[] };
    respond(out, status, "application/json", extra, body.as_bytes())
}

/// An answer sent as it is produced (`Transfer-Encoding: chunked`): each
/// [`Chunked::send`] is one chunk on the wire, flushed at once.
pub(crate) struct Chunked<'a, W: Write> {
    out: &'a mut W,
    /// Payload bytes sent (without the chunk framing).
    pub sent: u64,
}

impl<'a, W: Write> Chunked<'a, W> {
    pub fn start(
        out: &'a mut W,
        content_type: &str,
        extra: &[(&str, &str)],
    ) -> io::Result<Chunked<'a, W>> {
        let mut h = head(200, content_type, extra);
        h.push_str("Transfer-Encoding: chunked\r\n\r\n");
        out.write_all(h.as_bytes())?;
        out.flush()?;
        Ok(Chunked { out, sent: 0 })
    }

    pub fn send(&mut self, data: &[u8]) -> io::Result<()> {
        if data.is_empty() {
            // An empty chunk would end the answer.
            return Ok(());
        }
        write!(self.out, "{:x}\r\n", data.len())?;
        self.out.write_all(data)?;
        self.out.write_all(b"\r\n")?;
        self.out.flush()?;
        self.sent += data.len() as u64;
        Ok(())
    }

    pub fn finish(self) -> io::Result<()> {
        self.out.write_all(b"0\r\n\r\n")?;
        self.out.flush()
    }
}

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
