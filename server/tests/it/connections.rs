//! Connections over raw TCP: a request head over the limits is a problem that states the limit,
//! a request hyper cannot parse is a problem too, and a client that stops sending its request
//! head is disconnected within the header-read timeout, and so is an HTTP/2 peer that sends none.

use std::time::{Duration, Instant};

use crate::support::{TestServer, problem};
use glory_server::conn::{MAX_HEAD_BYTES, MAX_HEADERS, MAX_URI_BYTES};
use serde_json::Value;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

const ZERO_DELAY: f64 = 1e-12;

/// Sends `request` on a new connection and reads the answer to the end (the server closes the
/// connection after an answer hyper writes by itself).
async fn exchange(s: &TestServer, request: &[u8]) -> (u16, String, Value) {
    let mut c = TcpStream::connect(s.base.trim_start_matches("http://"))
        .await
        .unwrap();
    c.write_all(request).await.unwrap();
    let mut out = Vec::new();
    // A server that closes with some of the request unread resets the connection after its
    // answer; what came before the reset is the answer.
    let read = tokio::time::timeout(Duration::from_secs(10), c.read_to_end(&mut out))
        .await
        .expect("the server answers and closes");
    assert!(read.is_ok() || !out.is_empty(), "{read:?}");
    let text = String::from_utf8(out).unwrap();
    let (head, body) = text.split_once("\r\n\r\n").expect("a response head");
    let status = head[9..12].parse().unwrap();
    let head = head.to_ascii_lowercase();
    let length: usize = head
        .lines()
        .find_map(|l| l.strip_prefix("content-length: "))
        .expect("a content-length")
        .parse()
        .unwrap();
    assert_eq!(length, body.len(), "{head}");
    (
        status,
        head,
        serde_json::from_str(body).expect("a JSON body"),
    )
}

#[tokio::test]
async fn heads_over_the_limits_and_unparsable_requests_are_problems_with_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |_| {}).await;

    // A URI over the limit: 414, through the router (request id and all).
    let long = "x".repeat(MAX_URI_BYTES);
    let r = s
        .client
        .get(s.url(&format!("/v1/render.png?preset={long}")))
        .send()
        .await
        .unwrap();
    let p = problem(r, 414).await;
    assert_eq!(p["limit"], MAX_URI_BYTES as f64);
    assert_eq!(p["unit"], "bytes");
    assert!(p["detail"].as_str().unwrap().contains("8192"), "{p}");
    // One just within it goes through (a 422 for the unknown preset).
    let within = format!("/v1/render.png?preset={}", "x".repeat(MAX_URI_BYTES - 40));
    assert!(within.len() <= MAX_URI_BYTES);
    problem(s.client.get(s.url(&within)).send().await.unwrap(), 422).await;

    // Header fields over the byte limit, and too many of them: hyper's 431, with a body.
    let big = format!(
        "GET /healthz HTTP/1.1\r\nhost: x\r\nx-big: {}\r\n\r\n",
        "a".repeat(MAX_HEAD_BYTES)
    );
    let many: String = (0..=MAX_HEADERS)
        .map(|i| format!("x-h{i}: {i}\r\n"))
        .collect();
    let many = format!("GET /healthz HTTP/1.1\r\nhost: x\r\n{many}\r\n");
    for request in [big, many] {
        let (status, head, p) = exchange(&s, request.as_bytes()).await;
        assert_eq!(status, 431);
        assert!(
            head.contains("content-type: application/problem+json"),
            "{head}"
        );
        assert_eq!(p["status"], 431);
        assert_eq!(p["title"], "Request Header Fields Too Large");
        assert_eq!(p["limit"], MAX_HEAD_BYTES as f64);
        assert_eq!(p["unit"], "bytes");
        assert!(p["detail"].as_str().unwrap().contains("65536"), "{p}");
    }

    // Not HTTP: hyper's 400, with a body.
    let (status, _, p) = exchange(&s, b"GET / HTTP/1.1\r\nno colon here\r\n\r\n").await;
    assert_eq!(status, 400);
    assert_eq!(p["status"], 400);
    assert!(p["detail"].is_string(), "{p}");

    // The server is unharmed, and answers on a kept-alive connection as before.
    for _ in 0..3 {
        let r = s.client.get(s.url("/healthz")).send().await.unwrap();
        assert_eq!(r.status(), 200);
    }
    s.stop().await;
}

#[tokio::test]
async fn a_client_that_stops_sending_its_request_head_is_disconnected_within_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |c| c.header_read_timeout_s = 1.0).await;
    let addr = s.base.trim_start_matches("http://").to_string();
    let t0 = Instant::now();
    // Half a request line, half a head, and nothing at all.
    let mut conns = Vec::new();
    for start in [
        &b"GET /v1/ren"[..],
        b"GET /v1/ren",
        b"GET /healthz HTTP/1.1\r\nhost: x\r\n",
        b"",
    ] {
        let mut c = TcpStream::connect(&addr).await.unwrap();
        c.write_all(start).await.unwrap();
        conns.push(c);
    }
    // Meanwhile the server answers others.
    let r = s.client.get(s.url("/healthz")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    for mut c in conns {
        let mut buf = [0u8; 256];
        let read = tokio::time::timeout(Duration::from_secs(5), c.read(&mut buf))
            .await
            .expect("the connection is closed within the limit");
        // Closed: the end of the stream, or a reset.
        assert!(matches!(read, Ok(0) | Err(_)), "{read:?}");
    }
    let took = t0.elapsed();
    assert!(
        took >= Duration::from_millis(900) && took < Duration::from_secs(4),
        "{took:?}"
    );
    s.stop().await;
}

/// Reads one HTTP/2 frame (RFC 9113 §4.1): its type, flags and payload.
async fn read_frame(c: &mut TcpStream) -> std::io::Result<(u8, u8, Vec<u8>)> {
    let mut head = [0u8; 9];
    c.read_exact(&mut head).await?;
    let len = u32::from_be_bytes([0, head[0], head[1], head[2]]) as usize;
    let mut payload = vec![0u8; len];
    c.read_exact(&mut payload).await?;
    Ok((head[3], head[4], payload))
}

/// An HTTP/2 frame on stream 0.
fn frame(kind: u8, flags: u8, payload: &[u8]) -> Vec<u8> {
    let len = (payload.len() as u32).to_be_bytes();
    let mut f = vec![len[1], len[2], len[3], kind, flags, 0, 0, 0, 0];
    f.extend_from_slice(payload);
    f
}

#[tokio::test]
async fn an_http2_peer_that_answers_pings_but_sends_no_request_is_shut_down_within_the_limit() {
    const SETTINGS: u8 = 4;
    const PING: u8 = 6;
    const GOAWAY: u8 = 7;
    const ACK: u8 = 1;
    let dir = tempfile::tempdir().unwrap();
    let s = TestServer::start(dir.path(), ZERO_DELAY, |c| c.header_read_timeout_s = 1.0).await;
    let mut c = TcpStream::connect(s.base.trim_start_matches("http://"))
        .await
        .unwrap();
    let t0 = Instant::now();
    // h2c with prior knowledge: the preface and empty settings, then only the answers a
    // well-behaved client owes (settings and ping acknowledgements), never a request.
    c.write_all(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n")
        .await
        .unwrap();
    c.write_all(&frame(SETTINGS, 0, &[])).await.unwrap();
    let mut goaway = None;
    let (mut pings, mut closed) = (0, None);
    while t0.elapsed() < Duration::from_secs(8) {
        match tokio::time::timeout(Duration::from_secs(8), read_frame(&mut c)).await {
            Err(_) => break,
            Ok(Err(_)) => {
                closed = Some(t0.elapsed());
                break;
            }
            Ok(Ok((SETTINGS, flags, _))) if flags & ACK == 0 => {
                c.write_all(&frame(SETTINGS, ACK, &[])).await.unwrap();
            }
            Ok(Ok((PING, flags, payload))) if flags & ACK == 0 => {
                pings += 1;
                c.write_all(&frame(PING, ACK, &payload)).await.unwrap();
            }
            Ok(Ok((GOAWAY, _, _))) => {
                goaway.get_or_insert(t0.elapsed());
            }
            Ok(Ok(_)) => {}
        }
    }
    let goaway = goaway.expect("the server sends GOAWAY to an idle HTTP/2 connection");
    let closed = closed.expect("and closes it");
    assert!(
        goaway >= Duration::from_millis(900) && closed < Duration::from_secs(4),
        "GOAWAY after {goaway:?}, closed after {closed:?}, {pings} pings answered"
    );
    // Meanwhile, and after, the server answers others.
    let r = s.client.get(s.url("/healthz")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    s.stop().await;
}
