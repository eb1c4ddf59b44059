//! The brake on failed sign-ins: a token bucket per client address. Each bearer token
//! that signs no one in, and each failed sign-in on `/login`, takes a token from its
//! address's bucket; the bucket holds [`BrakeConfig::burst`] and refills at
//! [`BrakeConfig::per_minute`]. While an address's bucket is empty, its attempts are
//! answered 429 with `Retry-After` before any lookup (the point: guessing costs the
//! database nothing). A valid token is never slowed: a token verified in the last second
//! is answered from memory whatever its address, one that signed someone in within ten
//! minutes is looked up again even from a braked address
//! (`crate::auth::tokens::TokenCache::known`), and other addresses have buckets of their
//! own. With 256-bit tokens guessing is hopeless anyway; this bounds what it costs.
//!
//! The address is the connection's peer, or, when that peer is one of
//! [`BrakeConfig::trusted_proxies`], the last address in `X-Forwarded-For` that is not a
//! trusted proxy (a client cannot choose its bucket by sending that header itself). IPv6
//! addresses count by their /64, what one subscriber is usually given. At most
//! [`MAX_ADDRESSES`] buckets are kept; full buckets carry nothing and are dropped first.

use std::collections::HashMap;
use std::net::{IpAddr, Ipv6Addr};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use axum::http::HeaderMap;

/// The most client addresses tracked at once.
pub const MAX_ADDRESSES: usize = 100_000;

/// Settings (`--auth-brake-burst`, `--auth-brake-per-minute`, `--trusted-proxy`).
#[derive(Debug, Clone, PartialEq)]
pub struct BrakeConfig {
    /// Failed attempts an address may make at once.
    pub burst: u32,
    /// Failed attempts an address regains per minute.
    pub per_minute: u32,
    /// Peers whose `X-Forwarded-For` names the client (a TLS proxy in front of the node).
    pub trusted_proxies: Vec<IpAddr>,
}

impl Default for BrakeConfig {
    fn default() -> Self {
        BrakeConfig {
            burst: 10,
            per_minute: 60,
            trusted_proxies: Vec::new(),
        }
    }
}

/// The address a request counts against: see the module doc.
pub fn client_address(peer: IpAddr, headers: &HeaderMap, trusted: &[IpAddr]) -> IpAddr {
    if !trusted.contains(&peer) {
        return peer;
    }
    let forwarded = headers
        .get_all("x-forwarded-for")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .map(str::trim)
        .collect::<Vec<_>>();
    for hop in forwarded.iter().rev() {
        match hop.parse::<IpAddr>() {
            Ok(ip) if trusted.contains(&ip) => continue,
            Ok(ip) => return ip,
            // A hop the proxy did not write cannot be told apart: count the proxy.
            Err(_) => return peer,
        }
    }
    peer
}

/// The bucket an address counts in: itself for IPv4, its /64 for IPv6.
fn bucket_key(ip: IpAddr) -> IpAddr {
    match ip {
        IpAddr::V4(_) => ip,
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => IpAddr::V4(v4),
            None => {
                let s = v6.segments();
                IpAddr::V6(Ipv6Addr::new(s[0], s[1], s[2], s[3], 0, 0, 0, 0))
            }
        },
    }
}

#[derive(Debug, Clone, Copy)]
struct Bucket {
    tokens: f64,
    at: Instant,
}

/// The buckets (see the module doc).
#[derive(Debug)]
pub struct Brake {
    config: BrakeConfig,
    buckets: Mutex<HashMap<IpAddr, Bucket>>,
}

impl Brake {
    pub fn new(config: BrakeConfig) -> Brake {
        Brake {
            config,
            buckets: Mutex::new(HashMap::new()),
        }
    }

    pub fn config(&self) -> &BrakeConfig {
        &self.config
    }

    fn rate_per_s(&self) -> f64 {
        f64::from(self.config.per_minute.max(1)) / 60.0
    }

    fn refilled(&self, b: Bucket, now: Instant) -> f64 {
        let burst = f64::from(self.config.burst.max(1));
        (b.tokens + now.duration_since(b.at).as_secs_f64() * self.rate_per_s()).min(burst)
    }

    /// `Err(retry after)` while `ip` has no failed attempt left.
    pub fn check(&self, ip: IpAddr) -> Result<(), Duration> {
        let now = Instant::now();
        let buckets = self.buckets.lock().unwrap_or_else(|p| p.into_inner());
        match buckets.get(&bucket_key(ip)) {
            Some(b) if self.refilled(*b, now) < 1.0 => {
                let wait = (1.0 - self.refilled(*b, now)) / self.rate_per_s();
                Err(Duration::from_secs_f64(wait.max(0.0)).max(Duration::from_secs(1)))
            }
            _ => Ok(()),
        }
    }

    /// Count a failed attempt from `ip`.
    pub fn failed(&self, ip: IpAddr) {
        let now = Instant::now();
        let burst = f64::from(self.config.burst.max(1));
        let mut buckets = self.buckets.lock().unwrap_or_else(|p| p.into_inner());
        if buckets.len() >= MAX_ADDRESSES {
            buckets.retain(|_, b| self.refilled(*b, now) < burst);
            if buckets.len() >= MAX_ADDRESSES {
                buckets.clear();
            }
        }
        let key = bucket_key(ip);
        let left = buckets.get(&key).map_or(burst, |b| self.refilled(*b, now));
        buckets.insert(
            key,
            Bucket {
                tokens: (left - 1.0).max(0.0),
                at: now,
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(xff: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert("x-forwarded-for", xff.parse().expect("a header value"));
        h
    }

    #[test]
    fn forwarded_for_counts_only_through_a_trusted_proxy() {
        let proxy: IpAddr = "10.0.0.1".parse().expect("ip");
        let client: IpAddr = "203.0.113.7".parse().expect("ip");
        let h = headers("198.51.100.1, 203.0.113.7");
        assert_eq!(
            client_address(proxy, &h, &[proxy]),
            client,
            "the last hop the proxy wrote"
        );
        assert_eq!(
            client_address(proxy, &h, &[]),
            proxy,
            "no proxy trusted: the peer"
        );
        assert_eq!(
            client_address(client, &h, &[proxy]),
            client,
            "a client's own header is ignored"
        );
        assert_eq!(client_address(proxy, &headers("junk"), &[proxy]), proxy);
        assert_eq!(client_address(proxy, &HeaderMap::new(), &[proxy]), proxy);
    }

    #[test]
    fn an_address_is_braked_after_its_burst_and_others_are_not() {
        let brake = Brake::new(BrakeConfig {
            burst: 3,
            per_minute: 60,
            trusted_proxies: vec![],
        });
        let a: IpAddr = "203.0.113.7".parse().expect("ip");
        let b: IpAddr = "203.0.113.8".parse().expect("ip");
        for _ in 0..3 {
            assert!(brake.check(a).is_ok());
            brake.failed(a);
        }
        let wait = brake.check(a).expect_err("braked");
        assert!(
            wait >= Duration::from_secs(1) && wait <= Duration::from_secs(2),
            "{wait:?}"
        );
        assert!(brake.check(b).is_ok());
        // The same /64 is one bucket.
        let v6a: IpAddr = "2001:db8:1:2::1".parse().expect("ip");
        let v6b: IpAddr = "2001:db8:1:2:ffff::9".parse().expect("ip");
        for _ in 0..3 {
            brake.failed(v6a);
        }
        assert!(brake.check(v6b).is_err());
    }
}
