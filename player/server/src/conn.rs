//! Connections: accepted on the tokio runtime, counted against
//! `max_connections` at once (503 beyond), their head checked at the edge
//! ([`crate::http::read_head`]), then served by hyper (HTTP/1.1, one
//! request per connection, upgrades for `/live`) with axum's router
//! ([`crate::routes`]).

use std::convert::Infallible;
use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::task::{Context, Poll, ready};
use std::time::Duration;

use axum::Router;
use axum::body::Body;
use axum::response::IntoResponse;
use hyper_util::rt::TokioIo;
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::time::Sleep;
use tower_service::Service;

use crate::error::{RequestError, ServeError};
use crate::http::{self, Target};
use crate::{Shared, Slot};

/// Connections being answered 503 at once, beyond which a connection over
/// the limit is closed without a word (a flood costs no more than this).
const MAX_REJECTING: usize = 256;

/// A connection's place, reachable from its request (a `/live` session
/// keeps it after hyper hands the socket over).
#[derive(Clone)]
pub(crate) struct ConnectionSlot(#[allow(dead_code)] pub Arc<Slot>);

/// Accepts until [`crate::StopHandle::stop`], then gives the connections
/// open `io_timeout` to end.
pub(crate) async fn accept_loop(
    listener: std::net::TcpListener,
    shared: Arc<Shared>,
) -> Result<(), ServeError> {
    let listener = TcpListener::from_std(listener).map_err(ServeError::Accept)?;
    let app = crate::routes::router(shared.clone());
    let limits = &shared.config.limits;
    let mut failures = 0u32;
    loop {
        let accepted = tokio::select! {
            biased;
            _ = shared.stopped.notified() => break,
            a = listener.accept() => a,
        };
        if shared.stop.load(Ordering::SeqCst) {
            break;
        }
        let tcp = match accepted {
            Ok((tcp, _)) => {
                failures = 0;
                tcp
            }
            // Out of file descriptors, a connection reset before accept:
            // wait and go on; only a long run of failures stops us.
            Err(e) => {
                failures += 1;
                if failures > 1000 {
                    return Err(ServeError::Accept(e));
                }
                tokio::time::sleep(Duration::from_millis(10)).await;
                continue;
            }
        };
        let _ = tcp.set_nodelay(true);
        // Counted here, in the order connections arrive, before any task
        // runs: a connection held open keeps its place from its accept on.
        match Slot::take(&shared.connections, limits.max_connections) {
            Some(slot) => {
                tokio::spawn(connection(tcp, shared.clone(), app.clone(), slot));
            }
            None => {
                if let Some(rejecting) = Slot::take(&shared.rejecting, MAX_REJECTING) {
                    let e = RequestError::Busy {
                        what: "connections",
                        limit: limits.max_connections,
                    };
                    tokio::spawn(async move {
                        answer_and_close(tcp, &e).await;
                        drop(rejecting);
                    });
                }
            }
        }
    }
    drop(listener);
    let grace = tokio::time::Instant::now() + limits.io_timeout;
    while shared.connections.load(Ordering::SeqCst) > 0 && tokio::time::Instant::now() < grace {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    Ok(())
}

/// One connection: its head checked, then one request through hyper and
/// the router, the whole within `connection_timeout`.
async fn connection(mut tcp: TcpStream, shared: Arc<Shared>, app: Router, slot: Slot) {
    let limits = shared.config.limits.clone();
    let whole = limits.connection_timeout;
    let slot = ConnectionSlot(Arc::new(slot));
    let exchange = async move {
        let head = match http::read_head(&mut tcp, &limits).await {
            Ok(Some(head)) => head,
            Ok(None) => return,
            Err(e) => {
                answer_and_close(tcp, &e).await;
                return;
            }
        };
        let io = Conn {
            early: head,
            at: 0,
            tcp,
            write_timeout: limits.io_timeout,
            stall: None,
        };
        let service = hyper::service::service_fn(move |req: hyper::Request<_>| {
            let mut app = app.clone();
            let shared = shared.clone();
            let slot = slot.clone();
            async move {
                let mut answer = match edge(req, &shared) {
                    Ok(mut req) => {
                        req.extensions_mut().insert(slot);
                        match app.call(req.map(Body::new)).await {
                            Ok(r) => r,
                            Err(never) => match never {},
                        }
                    }
                    Err(e) => e.into_response(),
                };
                http::finish_headers(&mut answer);
                Ok::<_, Infallible>(answer)
            }
        });
        let _ = hyper::server::conn::http1::Builder::new()
            .keep_alive(false)
            // The head was bounded at the edge already.
            .max_buf_size(limits.max_head_bytes.max(8192).saturating_mul(2))
            .serve_connection(TokioIo::new(io), service)
            .with_upgrades()
            .await;
    };
    // Dropping the exchange at its deadline drops its answer's body, which
    // stops the stream's producer at its next record.
    let _ = tokio::time::timeout(whole, exchange).await;
}

/// Checks that need the decoded request: its target, and on loopback its
/// `Host`. The target goes to the handlers as an extension.
fn edge<B>(mut req: hyper::Request<B>, shared: &Shared) -> Result<hyper::Request<B>, RequestError> {
    let target = Target::of(req.uri())?;
    let host = req
        .headers()
        .get(hyper::header::HOST)
        .map(|h| h.to_str().unwrap_or("\u{fffd}"));
    check_host(host, shared)?;
    req.extensions_mut().insert(target);
    Ok(req)
}

/// On a loopback address, only loopback names may be the `Host`: a page
/// elsewhere whose name resolves to 127.0.0.1 (DNS rebinding) is refused.
fn check_host(host: Option<&str>, shared: &Shared) -> Result<(), RequestError> {
    if !crate::is_loopback(&shared.addr) {
        return Ok(());
    }
    let Some(host) = host else {
        // HTTP/1.0 clients send none; they reach loopback from this machine.
        return Ok(());
    };
    let name = match host.strip_prefix('[') {
        Some(v6) => v6.split(']').next().unwrap_or(""),
        None => host.rsplit_once(':').map_or(host, |(n, _)| n),
    };
    let name = name.to_ascii_lowercase();
    let loopback = name == "localhost"
        || name.ends_with(".localhost")
        || name
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback());
    if loopback {
        Ok(())
    } else {
        Err(RequestError::Forbidden(format!(
            "Host {} is not this loopback server",
            crate::error::quote(host)
        )))
    }
}

/// Answers `e` on a connection whose request was not read to its end, and
/// closes it: closing a socket with unread bytes makes the kernel send a
/// reset, which may reach the client before it has read the answer and
/// discard it (a 503 arrived as "connection reset" under load). So the
/// sending side is shut first and what the client still sends is read and
/// dropped, for at most half a second and 64 KiB.
async fn answer_and_close(mut tcp: TcpStream, e: &RequestError) {
    let bytes = http::error_bytes(e);
    let written = tokio::time::timeout(http::EDGE_WRITE_TIMEOUT, tcp.write_all(&bytes)).await;
    if !matches!(written, Ok(Ok(()))) {
        return;
    }
    let _ = tcp.shutdown().await;
    let deadline = tokio::time::Instant::now() + Duration::from_millis(500);
    let mut sink = [0u8; 4096];
    let mut drained = 0usize;
    while drained < 64 * 1024 {
        match tokio::time::timeout_at(deadline, tcp.read(&mut sink)).await {
            Ok(Ok(n)) if n > 0 => drained += n,
            _ => break,
        }
    }
}

/// The socket as hyper sees it: the bytes the edge read first, then the
/// socket itself; a write that makes no progress for `write_timeout` fails
/// (a client that stops reading a stream frees its place).
pub(crate) struct Conn {
    early: Vec<u8>,
    at: usize,
    tcp: TcpStream,
    write_timeout: Duration,
    stall: Option<Pin<Box<Sleep>>>,
}

impl Conn {
    /// `Pending` from the socket: pending still, or the stall's timeout.
    fn stalled<T>(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<T>> {
        let timeout = self.write_timeout;
        let stall = self
            .stall
            .get_or_insert_with(|| Box::pin(tokio::time::sleep(timeout)));
        ready!(stall.as_mut().poll(cx));
        Poll::Ready(Err(io::Error::new(
            io::ErrorKind::TimedOut,
            "the client stopped reading",
        )))
    }

    fn progressed<T>(&mut self, r: io::Result<T>) -> Poll<io::Result<T>> {
        self.stall = None;
        Poll::Ready(r)
    }
}

impl AsyncRead for Conn {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        if this.at < this.early.len() {
            let n = (this.early.len() - this.at).min(buf.remaining());
            buf.put_slice(&this.early[this.at..this.at + n]);
            this.at += n;
            if this.at == this.early.len() {
                this.early = Vec::new();
                this.at = 0;
            }
            return Poll::Ready(Ok(()));
        }
        Pin::new(&mut this.tcp).poll_read(cx, buf)
    }
}

impl AsyncWrite for Conn {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        match Pin::new(&mut this.tcp).poll_write(cx, buf) {
            Poll::Ready(r) => this.progressed(r),
            Poll::Pending => this.stalled(cx),
        }
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        match Pin::new(&mut this.tcp).poll_write_vectored(cx, bufs) {
            Poll::Ready(r) => this.progressed(r),
            Poll::Pending => this.stalled(cx),
        }
    }

    fn is_write_vectored(&self) -> bool {
        self.tcp.is_write_vectored()
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        match Pin::new(&mut this.tcp).poll_flush(cx) {
            Poll::Ready(r) => this.progressed(r),
            Poll::Pending => this.stalled(cx),
        }
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        match Pin::new(&mut this.tcp).poll_shutdown(cx) {
            Poll::Ready(r) => this.progressed(r),
            Poll::Pending => this.stalled(cx),
        }
    }
}
