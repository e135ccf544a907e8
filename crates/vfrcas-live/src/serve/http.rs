//! A minimal HTTP/1.1 GET client over [`std::net::TcpStream`], for polling a receiver's
//! `aircraft.json` (tar1090's and dump1090-fa's `/data/aircraft.json`): plain `http://` only,
//! a body framed by `Content-Length`, by chunked transfer-encoding or by the end of the
//! connection, no compression asked for, one deadline for the whole exchange, a status other
//! than 200 an error that names it, and redirects not followed but reported with where they
//! point.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

/// The largest body taken, bytes (a busy receiver's aircraft.json is a few hundred kB).
pub const MAX_BODY: usize = 32 << 20;
/// The largest response head taken, bytes.
const MAX_HEAD: usize = 64 << 10;

/// An `http://host[:port]/path` address.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Url {
    /// The host, as given (a name, an IPv4 address or a bracketed IPv6 one).
    pub host: String,
    /// The port (80 when not given).
    pub port: u16,
    /// The path and query, from its `/`.
    pub path: String,
}

impl std::fmt::Display for Url {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "http://{}:{}{}", self.host, self.port, self.path)
    }
}

impl Url {
    /// Parses `http://host[:port][/path]`.
    pub fn parse(s: &str) -> Result<Url, String> {
        let t = s.trim();
        let rest = match t.split_once("://") {
            Some((scheme, rest)) if scheme.eq_ignore_ascii_case("http") => rest,
            Some((scheme, _)) if scheme.eq_ignore_ascii_case("https") => {
                return Err(format!(
                    "'{s}': https is not supported; poll the receiver over plain http on the local network"
                ))
            }
            Some((scheme, _)) => return Err(format!("'{s}': scheme '{scheme}' is not http")),
            None => return Err(format!("'{s}' is not an http:// URL")),
        };
        let (authority, path) = match rest.find('/') {
            Some(i) => (&rest[..i], &rest[i..]),
            None => (rest, "/"),
        };
        let path = path.split('#').next().unwrap_or("/");
        if authority.contains('@') {
            return Err(format!("'{s}': user names in URLs are not supported"));
        }
        let (host, port) = match authority.rsplit_once(':') {
            Some((h, p)) if !h.ends_with(':') && (h.starts_with('[') || !h.contains(':')) => {
                let port = p
                    .parse::<u16>()
                    .map_err(|_| format!("'{s}': port '{p}' is not a number from 0 to 65535"))?;
                (h, port)
            }
            _ => (authority, 80),
        };
        if host.is_empty() || path.bytes().any(|b| b.is_ascii_whitespace() || b < 0x20) {
            return Err(format!("'{s}': no host, or a path with spaces"));
        }
        Ok(Url {
            host: host.to_string(),
            port,
            path: path.to_string(),
        })
    }

    fn socket_addr(&self) -> Result<SocketAddr, String> {
        let h = self.host.trim_start_matches('[').trim_end_matches(']');
        (h, self.port)
            .to_socket_addrs()
            .map_err(|e| format!("cannot resolve {}: {e}", self.host))?
            .next()
            .ok_or_else(|| format!("cannot resolve {}: no address", self.host))
    }
}

/// Fetches `url` with GET, within `timeout` for the whole exchange; the body of a 200 answer.
pub fn get(url: &Url, timeout: Duration) -> Result<Vec<u8>, String> {
    let deadline = Instant::now() + timeout;
    let addr = url.socket_addr()?;
    let mut s = TcpStream::connect_timeout(&addr, timeout)
        .map_err(|e| format!("cannot connect to {addr}: {e}"))?;
    let host = if url.port == 80 {
        url.host.clone()
    } else {
        format!("{}:{}", url.host, url.port)
    };
    let request = format!(
        "GET {} HTTP/1.1\r\nHost: {host}\r\nUser-Agent: vfrcas/{}\r\nAccept: application/json\r\nAccept-Encoding: identity\r\nConnection: close\r\n\r\n",
        url.path,
        env!("CARGO_PKG_VERSION")
    );
    let _ = s.set_write_timeout(Some(timeout));
    s.write_all(request.as_bytes())
        .map_err(|e| format!("cannot send the request: {e}"))?;
    let mut r = Reader {
        s,
        buf: Vec::new(),
        pos: 0,
        deadline,
        eof: false,
    };
    // The head.
    let head_end = loop {
        if let Some(i) = find(&r.buf, b"\r\n\r\n") {
            break i + 4;
        }
        if r.buf.len() > MAX_HEAD {
            return Err(format!("response head longer than {MAX_HEAD} bytes"));
        }
        if !r.fill()? {
            return Err(if r.buf.is_empty() {
                "connection closed without an answer".into()
            } else {
                "connection closed in the response head".into()
            });
        }
    };
    let head = String::from_utf8_lossy(&r.buf[..head_end]).to_string();
    r.pos = head_end;
    let mut lines = head.split("\r\n");
    let status_line = lines.next().unwrap_or("");
    let mut parts = status_line.splitn(3, ' ');
    let (version, code, reason) = (parts.next(), parts.next(), parts.next().unwrap_or(""));
    let code: u16 = match (version, code.and_then(|c| c.parse().ok())) {
        (Some(v), Some(c)) if v.starts_with("HTTP/1.") => c,
        _ => {
            return Err(format!(
                "not an HTTP/1.x answer: '{}'",
                status_line.chars().take(60).collect::<String>()
            ))
        }
    };
    let header = |name: &str| {
        head.split("\r\n").skip(1).find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.trim()
                .eq_ignore_ascii_case(name)
                .then(|| v.trim().to_string())
        })
    };
    if (300..400).contains(&code) {
        return Err(format!(
            "HTTP {code} {reason}: redirected to {} (not followed: give that URL)",
            header("location").unwrap_or_else(|| "nowhere".into())
        ));
    }
    if code != 200 {
        return Err(format!("HTTP {code} {reason}"));
    }
    let chunked =
        header("transfer-encoding").is_some_and(|v| v.to_ascii_lowercase().contains("chunked"));
    if let Some(enc) = header("content-encoding").filter(|e| !e.eq_ignore_ascii_case("identity")) {
        return Err(format!(
            "the body is {enc}-encoded, which was not asked for"
        ));
    }
    if chunked {
        return r.chunked();
    }
    match header("content-length") {
        Some(l) => {
            let n: usize = l
                .parse()
                .map_err(|_| format!("Content-Length '{l}' is not a number"))?;
            if n > MAX_BODY {
                return Err(format!("body of {n} bytes is more than {MAX_BODY}"));
            }
            r.take(n)
        }
        None => {
            while r.fill()? {
                if r.buf.len() - r.pos > MAX_BODY {
                    return Err(format!("body longer than {MAX_BODY} bytes"));
                }
            }
            Ok(r.buf[r.pos..].to_vec())
        }
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

struct Reader {
    s: TcpStream,
    buf: Vec<u8>,
    /// Where the unread part of `buf` starts.
    pos: usize,
    deadline: Instant,
    eof: bool,
}

impl Reader {
    /// Reads more; false at the end of the connection.
    fn fill(&mut self) -> Result<bool, String> {
        if self.eof {
            return Ok(false);
        }
        let left = self.deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err("timed out".into());
        }
        let _ = self.s.set_read_timeout(Some(left));
        let mut chunk = [0u8; 16384];
        loop {
            return match self.s.read(&mut chunk) {
                Ok(0) => {
                    self.eof = true;
                    Ok(false)
                }
                Ok(n) => {
                    self.buf.extend_from_slice(&chunk[..n]);
                    Ok(true)
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    Err("timed out".into())
                }
                Err(e) => Err(format!("read error: {e}")),
            };
        }
    }

    /// The next `n` bytes.
    fn take(&mut self, n: usize) -> Result<Vec<u8>, String> {
        while self.buf.len() - self.pos < n {
            if !self.fill()? {
                return Err(format!(
                    "body cut short: {} of {n} bytes",
                    self.buf.len() - self.pos
                ));
            }
        }
        let out = self.buf[self.pos..self.pos + n].to_vec();
        self.pos += n;
        Ok(out)
    }

    /// A line ending in CRLF, without it.
    fn line(&mut self) -> Result<String, String> {
        loop {
            if let Some(i) = find(&self.buf[self.pos..], b"\r\n") {
                let l = String::from_utf8_lossy(&self.buf[self.pos..self.pos + i]).to_string();
                self.pos += i + 2;
                return Ok(l);
            }
            if self.buf.len() - self.pos > 1024 {
                return Err("chunk size line too long".into());
            }
            if !self.fill()? {
                return Err("body cut short in a chunk size line".into());
            }
        }
    }

    fn chunked(&mut self) -> Result<Vec<u8>, String> {
        let mut body = Vec::new();
        loop {
            let l = self.line()?;
            let size = l.split(';').next().unwrap_or("").trim();
            let n = usize::from_str_radix(size, 16).map_err(|_| {
                format!(
                    "chunk size '{}' is not hex",
                    size.chars().take(20).collect::<String>()
                )
            })?;
            if n == 0 {
                // Trailers, up to the empty line; a server that closes here is fine too.
                while let Ok(t) = self.line() {
                    if t.is_empty() {
                        break;
                    }
                }
                return Ok(body);
            }
            if body.len() + n > MAX_BODY {
                return Err(format!("body longer than {MAX_BODY} bytes"));
            }
            body.extend(self.take(n)?);
            if !self.take(2)?.eq(b"\r\n") {
                return Err("chunk not followed by CRLF".into());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::TcpListener;

    /// A server that answers one request with `answer` (split in pieces, with pauses), and
    /// returns the request it got.
    fn serve_once(answer: Vec<Vec<u8>>, pause: Duration) -> (Url, std::thread::JoinHandle<String>) {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = l.local_addr().unwrap().port();
        let h = std::thread::spawn(move || {
            let (mut s, _) = l.accept().unwrap();
            let mut req = Vec::new();
            let mut b = [0u8; 1024];
            while find(&req, b"\r\n\r\n").is_none() {
                let n = s.read(&mut b).unwrap();
                if n == 0 {
                    break;
                }
                req.extend_from_slice(&b[..n]);
            }
            for piece in answer {
                if s.write_all(&piece).is_err() {
                    break;
                }
                let _ = s.flush();
                std::thread::sleep(pause);
            }
            String::from_utf8(req).unwrap()
        });
        let url = Url::parse(&format!("http://127.0.0.1:{port}/data/aircraft.json")).unwrap();
        (url, h)
    }

    #[test]
    fn urls_are_read() {
        assert_eq!(
            Url::parse("http://localhost:8080/data/aircraft.json"),
            Ok(Url {
                host: "localhost".into(),
                port: 8080,
                path: "/data/aircraft.json".into()
            })
        );
        let u = Url::parse("HTTP://10.0.0.5").unwrap();
        assert_eq!((u.port, u.path.as_str()), (80, "/"));
        let u = Url::parse("http://[::1]:8080/skyaware/data/aircraft.json?x=1#f").unwrap();
        assert_eq!(
            (u.host.as_str(), u.path.as_str()),
            ("[::1]", "/skyaware/data/aircraft.json?x=1")
        );
        assert!(Url::parse("https://x/y")
            .unwrap_err()
            .contains("https is not supported"));
        assert!(Url::parse("ftp://x/y").unwrap_err().contains("not http"));
        assert!(Url::parse("http://x:99999/")
            .unwrap_err()
            .contains("port '99999'"));
        assert!(Url::parse("/run/readsb/aircraft.json")
            .unwrap_err()
            .contains("not an http"));
    }

    #[test]
    fn a_content_length_body_is_read_whole_across_reads() {
        let body = b"{\"now\": 1, \"aircraft\": []}";
        let head = format!(
            "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
            body.len()
        );
        let (url, h) = serve_once(
            vec![
                head.as_bytes()[..10].to_vec(),
                head.as_bytes()[10..].to_vec(),
                body[..5].to_vec(),
                body[5..].to_vec(),
            ],
            Duration::from_millis(20),
        );
        assert_eq!(get(&url, Duration::from_secs(2)).unwrap(), body);
        let req = h.join().unwrap();
        assert!(
            req.starts_with("GET /data/aircraft.json HTTP/1.1\r\n"),
            "{req}"
        );
        assert!(
            req.contains(&format!("Host: 127.0.0.1:{}\r\n", url.port)),
            "{req}"
        );
        assert!(req.contains("Accept-Encoding: identity\r\n"), "{req}");
    }

    #[test]
    fn a_chunked_body_is_joined() {
        let (url, _h) = serve_once(
            vec![
                b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n4\r\n{\"no".to_vec(),
                b"\r\nB;ext=1\r\nw\": 1, \"air\r\n".to_vec(),
                b"e\r\ncraft\": []}   \r\n0\r\n\r\n".to_vec(),
            ],
            Duration::from_millis(20),
        );
        assert_eq!(
            get(&url, Duration::from_secs(2)).unwrap(),
            b"{\"now\": 1, \"aircraft\": []}   "
        );
    }

    #[test]
    fn errors_name_the_status_the_redirect_and_the_timeout() {
        let (url, _h) = serve_once(
            vec![b"HTTP/1.1 404 Not Found\r\nContent-Length: 9\r\n\r\nnot found".to_vec()],
            Duration::ZERO,
        );
        assert_eq!(
            get(&url, Duration::from_secs(2)).unwrap_err(),
            "HTTP 404 Not Found"
        );
        let (url, _h) = serve_once(
            vec![
                b"HTTP/1.1 301 Moved Permanently\r\nLocation: /tar1090/data/aircraft.json\r\n\r\n"
                    .to_vec(),
            ],
            Duration::ZERO,
        );
        assert_eq!(
            get(&url, Duration::from_secs(2)).unwrap_err(),
            "HTTP 301 Moved Permanently: redirected to /tar1090/data/aircraft.json (not followed: give that URL)"
        );
        // A server that sends half a body and then nothing.
        let (url, _h) = serve_once(
            vec![
                b"HTTP/1.1 200 OK\r\nContent-Length: 100\r\n\r\n{\"now\"".to_vec(),
                Vec::new(),
            ],
            Duration::from_millis(1500),
        );
        let t = Instant::now();
        assert_eq!(
            get(&url, Duration::from_millis(300)).unwrap_err(),
            "timed out"
        );
        assert!(t.elapsed() < Duration::from_millis(1000));
        // Closed early: the body is cut short.
        let (url, _h) = serve_once(
            vec![b"HTTP/1.1 200 OK\r\nContent-Length: 100\r\n\r\n{}".to_vec()],
            Duration::ZERO,
        );
        assert_eq!(
            get(&url, Duration::from_secs(2)).unwrap_err(),
            "body cut short: 2 of 100 bytes"
        );
        // Not HTTP at all, and nobody listening.
        let (url, _h) = serve_once(vec![b"SSH-2.0-OpenSSH\r\n\r\n".to_vec()], Duration::ZERO);
        assert!(get(&url, Duration::from_secs(2))
            .unwrap_err()
            .starts_with("not an HTTP/1.x answer"));
        let port = TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let url = Url::parse(&format!("http://127.0.0.1:{port}/")).unwrap();
        assert!(get(&url, Duration::from_secs(1))
            .unwrap_err()
            .starts_with("cannot connect"));
    }
}
