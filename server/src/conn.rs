//! Connections: the accept loop, the limits and the time limit on a request's head, and problem
//! bodies for the answers hyper writes by itself.
//!
//! `axum::serve` takes no configuration, so the service runs its own loop over hyper-util's
//! connection builder (HTTP/1.1 and HTTP/2, as axum's does) with:
//!
//! - a **header-read timeout** (`--header-read-timeout-s`): a client that has not sent a whole
//!   request head within it is disconnected, whether it sent half a request line, nothing at
//!   all, or sits idle on a kept-alive connection. Without it every such client held a
//!   connection (and its task and buffer) for as long as it liked. hyper times HTTP/1.1 heads
//!   only; a connection of either protocol that answers nothing and has begun no request within
//!   the same time ([`Activity`]) is shut down gracefully too, so that an HTTP/2 peer that
//!   answers pings but never sends a request (or stops sending them) does not hold it either;
//! - a **head limit**: the request line and header fields in at most [`MAX_HEAD_BYTES`] and
//!   [`MAX_HEADERS`] fields (431 beyond, from hyper or [`limit_head`]), and a URI of at most
//!   [`MAX_URI_BYTES`] (414, from [`limit_head`]).
//!
//! hyper answers a request it cannot parse or that breaks the head limit (400, 431) itself,
//! before any handler or middleware runs, with an empty body. [`ProblemIo`] sits between hyper
//! and the socket and writes such an answer as an RFC 9457 problem instead, so that every error
//! of the service has one shape. It also sends a body kept in a memory file
//! ([`crate::memfile`]) with `sendfile(2)` instead of copying it into the socket.
//!
//! Each connection's service ([`Edge`]) first offers the request to
//! [`crate::routes::render::answer_cached`], which answers a plain `GET` of a kept picture
//! without the router and its middleware (BENCHMARKS.md §7.1); everything else goes through
//! the router.

use std::future::Future;
use std::io;
use std::pin::{Pin, pin};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::task::{Context, Poll, ready};
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::Request;
use axum::http::StatusCode;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use hyper_util::server::conn::auto;
use hyper_util::service::TowerToHyperService;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpListener;
use tokio::sync::watch;

use crate::problem::Problem;

/// Largest request line plus header fields, bytes (hyper's read buffer while it reads a head).
pub const MAX_HEAD_BYTES: usize = 64 << 10;
/// Most header fields in one request.
pub const MAX_HEADERS: usize = 100;
/// Longest URI (path and query), bytes. Far above any request of this API (a picture's query
/// with a 1 nm wavelength list is under 2 KB), and below the head limit, so that a long URI is
/// a 414 that says so.
pub const MAX_URI_BYTES: usize = 8 << 10;

/// Serves `app` on `listener` until `shutdown` resolves; then stops accepting, lets every
/// connection finish the request it is serving (idle ones close at once), and returns when all
/// are closed.
pub(crate) async fn serve(
    listener: TcpListener,
    app: Router,
    state: crate::AppState,
    header_read_timeout: Duration,
    shutdown: impl Future<Output = ()> + Send + 'static,
) {
    let mut builder = auto::Builder::new(TokioExecutor::new());
    builder
        .http1()
        .timer(TokioTimer::new())
        .header_read_timeout(header_read_timeout)
        .max_buf_size(MAX_HEAD_BYTES)
        .max_headers(MAX_HEADERS);
    // HTTP/2 (h2c with prior knowledge) has no header-read timeout in hyper: a peer that stops
    // answering pings within the same time is dropped, and one that answers them but sends no
    // request is shut down by the idle watch below.
    builder
        .http2()
        .timer(TokioTimer::new())
        .keep_alive_interval(header_read_timeout)
        .keep_alive_timeout(header_read_timeout);
    let builder = Arc::new(builder);
    // `stop` tells connections to shut down gracefully; `open` has one receiver per connection,
    // so that its sender's `closed()` resolves when the last one is gone.
    let (stop_tx, _) = watch::channel(false);
    let (open_tx, open_rx) = watch::channel(());
    let mut shutdown = pin!(shutdown);
    loop {
        let (stream, peer) = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok(c) => c,
                Err(e) => {
                    // Out of file descriptors and the like: wait rather than spin. An error of
                    // one connection (reset before it was accepted) is no reason to wait.
                    if !matches!(
                        e.kind(),
                        io::ErrorKind::ConnectionAborted
                            | io::ErrorKind::ConnectionReset
                            | io::ErrorKind::ConnectionRefused
                    ) {
                        tracing::error!(error = %e, "accept failed");
                        tokio::select! {
                            () = tokio::time::sleep(Duration::from_secs(1)) => {}
                            () = &mut shutdown => break,
                        }
                    }
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        // As nginx's `tcp_nodelay on`: a response's last small segment is not held back by
        // Nagle's algorithm until the peer acknowledges the ones before.
        let _ = stream.set_nodelay(true);
        let builder = builder.clone();
        // The peer's address travels with each request (`ConnectInfo`), for the per-client
        // budgets of the admission policy.
        let activity = Arc::new(Activity::new());
        let service = TowerToHyperService::new(Edge {
            app: app.clone(),
            state: state.clone(),
            peer,
            activity: activity.clone(),
        });
        let mut stop = stop_tx.subscribe();
        let open = open_rx.clone();
        tokio::spawn(async move {
            let conn = builder.serve_connection(TokioIo::new(ProblemIo::new(stream)), service);
            let mut conn = pin!(conn);
            let ended = tokio::select! {
                ended = conn.as_mut() => ended,
                // The only change sent is the one to stop.
                _ = stop.changed() => {
                    conn.as_mut().graceful_shutdown();
                    conn.await
                }
                () = activity.idle(header_read_timeout) => {
                    conn.as_mut().graceful_shutdown();
                    conn.await
                }
            };
            // A client that hung up, sent garbage or took too long over its head: the
            // connection's business, not the service's.
            if let Err(e) = ended {
                tracing::debug!(%peer, error = %e, "connection ended");
            }
            drop(open);
        });
    }
    drop(listener);
    let _ = stop_tx.send(true);
    drop(open_rx);
    open_tx.closed().await;
}

/// The service of one connection: a cached picture's plain `GET` is answered at once
/// ([`crate::routes::render::answer_cached`]); every other request goes through the router, with
/// the peer's address (`ConnectInfo`, for the per-client budgets of the admission policy).
#[derive(Clone)]
struct Edge {
    app: Router,
    state: crate::AppState,
    peer: std::net::SocketAddr,
    activity: Arc<Activity>,
}

/// The requests of one connection: how many it is answering, and when it last began or finished
/// one (milliseconds since it opened).
struct Activity {
    opened: Instant,
    answering: AtomicUsize,
    last_ms: AtomicU64,
}

impl Activity {
    fn new() -> Activity {
        Activity {
            opened: Instant::now(),
            answering: AtomicUsize::new(0),
            last_ms: AtomicU64::new(0),
        }
    }

    fn now_ms(&self) -> u64 {
        u64::try_from(self.opened.elapsed().as_millis()).unwrap_or(u64::MAX)
    }

    /// A request begins; the guard ends it when its response is made (or dropped).
    fn begin(self: &Arc<Self>) -> Answering {
        self.answering.fetch_add(1, Ordering::AcqRel);
        self.last_ms.store(self.now_ms(), Ordering::Release);
        Answering(self.clone())
    }

    /// Resolves once the connection has answered nothing and begun nothing for `limit`.
    async fn idle(&self, limit: Duration) {
        let limit_ms = u64::try_from(limit.as_millis()).unwrap_or(u64::MAX).max(1);
        loop {
            let quiet = self
                .now_ms()
                .saturating_sub(self.last_ms.load(Ordering::Acquire));
            if self.answering.load(Ordering::Acquire) == 0 && quiet >= limit_ms {
                return;
            }
            let wait = limit_ms.saturating_sub(quiet).max(limit_ms / 4).max(10);
            tokio::time::sleep(Duration::from_millis(wait)).await;
        }
    }
}

/// A request being answered ([`Activity::begin`]).
struct Answering(Arc<Activity>);

impl Drop for Answering {
    fn drop(&mut self) {
        let a = &self.0;
        a.last_ms.store(a.now_ms(), Ordering::Release);
        a.answering.fetch_sub(1, Ordering::AcqRel);
    }
}

pin_project_lite::pin_project! {
    /// The router's answer to a request, holding the connection's [`Answering`] until it is made.
    struct Answer<F> {
        #[pin]
        inner: F,
        answering: Option<Answering>,
    }
}

impl<F: Future> Future for Answer<F> {
    type Output = F::Output;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<F::Output> {
        let this = self.project();
        let out = ready!(this.inner.poll(cx));
        this.answering.take();
        Poll::Ready(out)
    }
}

impl tower::Service<Request<hyper::body::Incoming>> for Edge {
    type Response = Response;
    type Error = std::convert::Infallible;
    type Future = futures::future::Either<
        std::future::Ready<Result<Response, std::convert::Infallible>>,
        Answer<<Router as tower::Service<Request<hyper::body::Incoming>>>::Future>,
    >;

    fn poll_ready(&mut self, _: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        // The router is always ready.
        Poll::Ready(Ok(()))
    }

    fn call(&mut self, mut req: Request<hyper::body::Incoming>) -> Self::Future {
        use futures::future::Either;
        let answering = self.activity.begin();
        if let Some(resp) = crate::routes::render::answer_cached(&self.state, &req) {
            return Either::Left(std::future::ready(Ok(resp)));
        }
        req.extensions_mut()
            .insert(axum::extract::ConnectInfo(self.peer));
        Either::Right(Answer {
            inner: tower::Service::call(&mut self.app, req),
            answering: Some(answering),
        })
    }
}

/// Middleware: a URI longer than [`MAX_URI_BYTES`] is a 414 problem, and a head of more than
/// [`MAX_HEAD_BYTES`] a 431 problem, each with its limit. hyper stops reading a head once its
/// buffer holds that much, but a longer one that arrives in one read gets through it.
pub async fn limit_head(req: Request, next: Next) -> Response {
    let uri = uri_bytes(&req);
    if uri > MAX_URI_BYTES {
        let mut p = Problem::status(StatusCode::URI_TOO_LONG).detail(format!(
            "the URI is {uri} bytes long; this server reads URIs of up to {MAX_URI_BYTES} bytes"
        ));
        p.limit = Some(MAX_URI_BYTES as f64);
        p.unit = Some("bytes".into());
        return closing(p);
    }
    let head = head_bytes(&req);
    if head > MAX_HEAD_BYTES {
        let mut p = head_too_large();
        p.detail = Some(format!("{} ({head} bytes)", p.detail.unwrap_or_default()));
        return closing(p);
    }
    next.run(req).await
}

fn uri_bytes<B>(req: &axum::http::Request<B>) -> usize {
    req.uri().path_and_query().map_or(0, |pq| pq.as_str().len())
}

/// The head as HTTP/1.1 writes it: `METHOD URI HTTP/1.1`, `name: value` lines, CRLFs.
fn head_bytes<B>(req: &axum::http::Request<B>) -> usize {
    req.method().as_str().len()
        + uri_bytes(req)
        + 12
        + req
            .headers()
            .iter()
            .map(|(k, v)| k.as_str().len() + v.len() + 4)
            .sum::<usize>()
        + 2
}

/// Whether `req` is within the limits that [`limit_head`] enforces.
pub(crate) fn head_within_limits<B>(req: &axum::http::Request<B>) -> bool {
    uri_bytes(req) <= MAX_URI_BYTES && head_bytes(req) <= MAX_HEAD_BYTES
}

/// `p` as the last response of its connection, as hyper's own answers to a bad head are: a
/// client that sends such heads is not one to keep talking to.
fn closing(p: Problem) -> Response {
    let mut resp = p.into_response();
    resp.headers_mut().insert(
        axum::http::header::CONNECTION,
        axum::http::HeaderValue::from_static("close"),
    );
    resp
}

/// 431 for a head over the limits.
fn head_too_large() -> Problem {
    let mut p = Problem::status(StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE).detail(format!(
        "the request line and header fields take more than {MAX_HEAD_BYTES} bytes, \
         or there are more than {MAX_HEADERS} header fields"
    ));
    p.limit = Some(MAX_HEAD_BYTES as f64);
    p.unit = Some("bytes".into());
    p
}

/// The problem for an answer hyper wrote by itself, by its status; `None` for a status hyper does
/// not answer with (or that this service's limits cannot cause).
fn automatic_problem(status: u16) -> Option<Problem> {
    match status {
        400 => Some(
            Problem::status(StatusCode::BAD_REQUEST)
                .detail("the request line or a header field is not HTTP/1.1"),
        ),
        431 => Some(head_too_large()),
        // hyper's own 414 (a URI over 65534 bytes) cannot happen: the head limit comes first,
        // and `limit_head` answers long URIs below it.
        _ => None,
    }
}

/// If `buf` starts with a response head that hyper wrote by itself — one of
/// [`automatic_problem`]'s statuses with no `Content-Type`, which every response of this
/// service's handlers and middleware has — its status and the head's length.
fn automatic_head(buf: &[u8]) -> Option<(u16, usize)> {
    let rest = buf
        .strip_prefix(b"HTTP/1.1 ")
        .or_else(|| buf.strip_prefix(b"HTTP/1.0 "))?;
    let status: u16 = std::str::from_utf8(rest.get(..3)?).ok()?.parse().ok()?;
    automatic_problem(status)?;
    let end = buf.windows(4).position(|w| w == b"\r\n\r\n")? + 4;
    let head = buf[..end].to_ascii_lowercase();
    let has = |name: &[u8]| head.windows(name.len()).any(|w| w == name);
    if has(b"\r\ncontent-type:")
        || (has(b"\r\ncontent-length:") && !has(b"\r\ncontent-length: 0\r\n"))
    {
        return None;
    }
    Some((status, end))
}

/// `head` (hyper's, for `status`) rewritten with a problem body: the same status line and other
/// fields, the problem's type and length, and `Connection: close` (hyper closes after it).
fn with_problem_body(status: u16, head: &[u8]) -> Vec<u8> {
    let body = automatic_problem(status)
        .and_then(|p| serde_json::to_vec(&p).ok())
        .unwrap_or_default();
    let text = String::from_utf8_lossy(head);
    let mut lines = text.split("\r\n").filter(|l| !l.is_empty());
    let mut out = String::new();
    out.push_str(lines.next().unwrap_or(""));
    out.push_str("\r\n");
    for line in lines {
        let name = line.split(':').next().unwrap_or("").trim();
        if !name.eq_ignore_ascii_case("content-length") && !name.eq_ignore_ascii_case("connection")
        {
            out.push_str(line);
            out.push_str("\r\n");
        }
    }
    out.push_str(&format!(
        "content-type: {}\r\ncontent-length: {}\r\nconnection: close\r\n\r\n",
        crate::problem::PROBLEM_JSON,
        body.len()
    ));
    let mut bytes = out.into_bytes();
    bytes.extend_from_slice(&body);
    bytes
}

/// A connection's socket, as hyper sees it: reads pass through; a response head that hyper wrote
/// by itself ([`automatic_head`]) is written with a problem body instead.
pub(crate) struct ProblemIo<T> {
    inner: T,
    /// The rewritten head being written, and how many bytes of hyper's it stands for (reported
    /// as written once the whole of it is).
    pending: Option<Pending>,
}

struct Pending {
    bytes: Vec<u8>,
    written: usize,
    replaces: usize,
}

impl<T> ProblemIo<T> {
    pub(crate) fn new(inner: T) -> Self {
        ProblemIo {
            inner,
            pending: None,
        }
    }
}

impl<T: AsyncWrite + Unpin> ProblemIo<T> {
    /// Writes what is left of the rewritten head.
    fn drive(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        if let Some(p) = &mut self.pending {
            while p.written < p.bytes.len() {
                let n = ready!(Pin::new(&mut self.inner).poll_write(cx, &p.bytes[p.written..]))?;
                if n == 0 {
                    return Poll::Ready(Err(io::ErrorKind::WriteZero.into()));
                }
                p.written += n;
            }
        }
        Poll::Ready(Ok(()))
    }

    /// Finishes the rewritten head and reports hyper's bytes as written.
    fn finish(&mut self, cx: &mut Context<'_>) -> Poll<io::Result<usize>> {
        ready!(self.drive(cx))?;
        Poll::Ready(Ok(self.pending.take().map_or(0, |p| p.replaces)))
    }

    fn start(&mut self, buf: &[u8]) -> bool {
        match automatic_head(buf) {
            Some((status, len)) => {
                self.pending = Some(Pending {
                    bytes: with_problem_body(status, &buf[..len]),
                    written: 0,
                    replaces: len,
                });
                true
            }
            None => false,
        }
    }
}

impl<T: Transport> AsyncRead for ProblemIo<T> {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().inner).poll_read(cx, buf)
    }
}

/// A connection's transport: a TCP stream sends the bodies kept in memory files
/// ([`crate::memfile`]) with `sendfile(2)`; other transports (tests' in-memory pipes) write
/// everything.
pub(crate) trait Transport: AsyncRead + AsyncWrite + Unpin {
    /// The TCP stream, where there is one.
    fn tcp(&self) -> Option<&tokio::net::TcpStream> {
        None
    }
}

impl Transport for tokio::net::TcpStream {
    fn tcp(&self) -> Option<&tokio::net::TcpStream> {
        Some(self)
    }
}

impl<T: Transport> AsyncWrite for ProblemIo<T> {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        // hyper offers the same bytes again until they are reported written.
        if this.pending.is_some() || this.start(buf) {
            return this.finish(cx);
        }
        if let Some(tcp) = this.inner.tcp()
            && let Some(sent) = zero_copy::poll_send(tcp, cx, &[io::IoSlice::new(buf)])
        {
            return sent;
        }
        Pin::new(&mut this.inner).poll_write(cx, buf)
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        let first = bufs.iter().find(|b| !b.is_empty());
        if this.pending.is_some() || first.is_some_and(|b| this.start(b)) {
            return this.finish(cx);
        }
        if let Some(tcp) = this.inner.tcp()
            && let Some(sent) = zero_copy::poll_send(tcp, cx, bufs)
        {
            return sent;
        }
        Pin::new(&mut this.inner).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        ready!(this.drive(cx))?;
        Pin::new(&mut this.inner).poll_flush(cx)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        ready!(this.drive(cx))?;
        Pin::new(&mut this.inner).poll_shutdown(cx)
    }
}

/// Writes that send a memory file's bytes ([`crate::memfile`]) with `sendfile(2)`.
mod zero_copy {
    use std::io;
    use std::task::{Context, Poll};

    use tokio::io::Interest;
    use tokio::net::TcpStream;

    /// `None` when no buffer of `bufs` is in a memory file (then the caller writes them as
    /// usual); else writes the buffers before the first that is (with `writev`), then as much of
    /// that one as the socket takes (with `sendfile`), and reports the bytes written in all,
    /// as a vectored write may.
    pub(super) fn poll_send(
        tcp: &TcpStream,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Option<Poll<io::Result<usize>>> {
        let (at, file) = bufs
            .iter()
            .enumerate()
            .find_map(|(i, b)| crate::memfile::find(b.as_ptr(), b.len()).map(|f| (i, f)))?;
        Some(loop {
            match tcp.poll_write_ready(cx) {
                Poll::Pending => break Poll::Pending,
                Poll::Ready(Err(e)) => break Poll::Ready(Err(e)),
                Poll::Ready(Ok(())) => {}
            }
            match tcp.try_io(Interest::WRITABLE, || send(tcp, &bufs[..at], file)) {
                Ok(n) => break Poll::Ready(Ok(n)),
                // Not ready after all: the readiness is cleared, and polled again.
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => continue,
                Err(e) => break Poll::Ready(Err(e)),
            }
        })
    }

    /// One attempt: `before` with `sendmsg`, then `file` (descriptor, offset, length) with
    /// `sendfile`. `WouldBlock` only when nothing was written.
    fn send(
        tcp: &TcpStream,
        before: &[io::IoSlice<'_>],
        file: (i32, u64, usize),
    ) -> io::Result<usize> {
        use std::os::fd::AsRawFd;
        let sock = tcp.as_raw_fd();
        let head: usize = before.iter().map(|b| b.len()).sum();
        let mut written = 0;
        if head > 0 {
            // SAFETY: an all-zero msghdr is a valid empty one.
            let mut msg: libc::msghdr = unsafe { std::mem::zeroed() };
            // `IoSlice` is ABI-compatible with `iovec`; at most IOV_MAX (1024 on Linux) of them.
            msg.msg_iov = before.as_ptr().cast::<libc::iovec>().cast_mut();
            msg.msg_iovlen = before.len().min(1024) as _;
            // MSG_MORE: the head waits for the body, so that both leave in the same segments
            // (not a small one that Nagle's algorithm holds until the peer's delayed ACK).
            // SAFETY: `msg` points at slices that live for the call.
            let w = unsafe { libc::sendmsg(sock, &msg, libc::MSG_MORE | libc::MSG_NOSIGNAL) };
            if w < 0 {
                return Err(io::Error::last_os_error());
            }
            written = w as usize;
            if written < head {
                return Ok(written);
            }
        }
        let (fd, offset, len) = file;
        let mut off = offset as libc::off_t;
        // SAFETY: both descriptors are open (the memory file's while its bytes are being
        // written), and `off` is a valid pointer.
        let sent = unsafe { libc::sendfile(sock, fd, &mut off, len) };
        if sent < 0 {
            let e = io::Error::last_os_error();
            return if written > 0 { Ok(written) } else { Err(e) };
        }
        Ok(written + sent as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_hypers_own_answers_are_rewritten() {
        let hyper_431 =
            b"HTTP/1.1 431 Request Header Fields Too Large\r\ncontent-length: 0\r\ndate: x\r\n\r\n";
        let (status, len) = automatic_head(hyper_431).unwrap();
        assert_eq!((status, len), (431, hyper_431.len()));
        let out = String::from_utf8(with_problem_body(431, hyper_431)).unwrap();
        let (head, body) = out.split_once("\r\n\r\n").unwrap();
        assert!(head.starts_with("HTTP/1.1 431 Request Header Fields Too Large\r\n"));
        assert!(head.contains("\r\ndate: x\r\n"));
        assert!(head.contains("\r\ncontent-type: application/problem+json\r\n"));
        assert!(head.contains(&format!("\r\ncontent-length: {}\r\n", body.len())));
        assert!(!head.contains("content-length: 0"));
        let p: serde_json::Value = serde_json::from_str(body).unwrap();
        assert_eq!(p["status"], 431);
        assert_eq!(p["limit"], MAX_HEAD_BYTES as f64);
        assert!(automatic_head(b"HTTP/1.1 400 Bad Request\r\n\r\n").is_some());

        for not_hypers in [
            &b"HTTP/1.1 431 Request Header Fields Too Large\r\ncontent-type: application/problem+json\r\ncontent-length: 9\r\n\r\n"[..],
            b"HTTP/1.1 400 Bad Request\r\nContent-Length: 12\r\n\r\n",
            b"HTTP/1.1 200 OK\r\ncontent-length: 0\r\n\r\n",
            b"HTTP/1.1 414 URI Too Long\r\ncontent-length: 0\r\n\r\n",
            b"HTTP/1.1 431 Request Header Fields Too Large\r\ncontent-length: 0\r\n",
            b"\x89PNG\r\n",
            b"",
        ] {
            assert!(automatic_head(not_hypers).is_none(), "{not_hypers:?}");
        }
    }
}
