//! The tokens file and bearer authentication.
//!
//! One `ROLE TOKEN` pair per line, roles `fleet` (vehicles and their reports), `requests`
//! (ride requests) and `read` (status, plans, events, metrics); `#` starts a comment. A token
//! may appear once. Tokens are kept only as SHA-256 digests and compared in constant time
//! against every entry, so neither the comparison nor the lookup's timing tells how much of a
//! guess was right.

use crate::ServeError;
use sha2::{Digest, Sha256};
use std::path::Path;
use subtle::ConstantTimeEq;

/// What a token may do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Role {
    /// Register vehicles and report their events.
    Fleet,
    /// Submit ride requests (and read them back).
    Requests,
    /// Read-only: status, plans, the event stream, metrics.
    Read,
}

impl Role {
    fn parse(s: &str) -> Option<Role> {
        match s {
            "fleet" => Some(Role::Fleet),
            "requests" => Some(Role::Requests),
            "read" => Some(Role::Read),
            _ => None,
        }
    }

    /// Its name in the tokens file.
    pub fn name(self) -> &'static str {
        match self {
            Role::Fleet => "fleet",
            Role::Requests => "requests",
            Role::Read => "read",
        }
    }
}

/// The index of a token in its file (for rate limits; never shown to clients).
pub type TokenId = usize;

/// The known tokens.
#[derive(Clone)]
pub struct Tokens {
    entries: Vec<([u8; 32], Role)>,
}

impl std::fmt::Debug for Tokens {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Tokens({} entries)", self.entries.len())
    }
}

fn digest(token: &str) -> [u8; 32] {
    Sha256::digest(token.as_bytes()).into()
}

/// The `(role, token)` pairs of a tokens file's text, checked: known roles, tokens of at least
/// 16 characters, each listed once, at least one. An error names the 1-based line.
fn entries(text: &str) -> Result<Vec<(Role, &str)>, (usize, String)> {
    let mut out: Vec<(Role, &str)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut parts = line.split_whitespace();
        let (Some(role), Some(token), None) = (parts.next(), parts.next(), parts.next()) else {
            return Err((i + 1, "expected `ROLE TOKEN`".into()));
        };
        let role = Role::parse(role).ok_or_else(|| {
            (
                i + 1,
                format!("unknown role `{role}` (expected fleet, requests or read)"),
            )
        })?;
        if token.len() < 16 {
            return Err((i + 1, "a token needs at least 16 characters".into()));
        }
        if out.iter().any(|(_, t)| *t == token) {
            return Err((i + 1, "this token is already listed".into()));
        }
        out.push((role, token));
    }
    if out.is_empty() {
        return Err((0, "no token: the service would refuse everyone".into()));
    }
    Ok(out)
}

fn read_text(path: &Path) -> Result<String, ServeError> {
    std::fs::read_to_string(path).map_err(|e| ServeError::Tokens {
        path: path.into(),
        line: 0,
        problem: e.to_string(),
    })
}

/// A client's tokens (the simulator driving a service, the load test): the first token of
/// each role in a tokens file.
#[derive(Clone)]
pub struct ClientTokens {
    /// Vehicles and their reports.
    pub fleet: String,
    /// Ride requests.
    pub requests: String,
    /// Reads.
    pub read: String,
}

impl ClientTokens {
    /// Reads a tokens file that lists a token of every role.
    pub fn read(path: &Path) -> Result<ClientTokens, ServeError> {
        let text = read_text(path)?;
        let err = |line, problem: String| ServeError::Tokens {
            path: path.into(),
            line,
            problem,
        };
        let entries = entries(&text).map_err(|(l, p)| err(l, p))?;
        let first = |role: Role| {
            entries
                .iter()
                .find(|(r, _)| *r == role)
                .map(|(_, t)| t.to_string())
                .ok_or_else(|| err(0, format!("a client needs a `{}` token", role.name())))
        };
        Ok(ClientTokens {
            fleet: first(Role::Fleet)?,
            requests: first(Role::Requests)?,
            read: first(Role::Read)?,
        })
    }
}

impl Tokens {
    /// Reads a tokens file.
    pub fn read(path: &Path) -> Result<Tokens, ServeError> {
        let text = read_text(path)?;
        Tokens::parse(&text).map_err(|(line, problem)| ServeError::Tokens {
            path: path.into(),
            line,
            problem,
        })
    }

    /// Parses a tokens file's text; an error names the 1-based line.
    pub fn parse(text: &str) -> Result<Tokens, (usize, String)> {
        let entries = entries(text)?
            .into_iter()
            .map(|(role, token)| (digest(token), role))
            .collect();
        Ok(Tokens { entries })
    }

    /// The role and id of a presented token, comparing against every entry in constant time.
    pub fn check(&self, presented: &str) -> Option<(Role, TokenId)> {
        let d = digest(presented);
        let mut found: Option<(Role, TokenId)> = None;
        for (i, (e, role)) in self.entries.iter().enumerate() {
            if bool::from(e.ct_eq(&d)) {
                found = Some((*role, i));
            }
        }
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_roles_comments_and_refuses_bad_lines() {
        let t = Tokens::parse(
            "# tokens\nfleet  fleet-token-0123456789\nread read-token-0123456789 # viewer\n\n",
        )
        .expect("tokens");
        assert_eq!(t.check("fleet-token-0123456789"), Some((Role::Fleet, 0)));
        assert_eq!(t.check("read-token-0123456789"), Some((Role::Read, 1)));
        assert_eq!(t.check("read-token-012345678"), None);
        assert_eq!(t.check(""), None);
        assert_eq!(
            Tokens::parse("admin x0123456789abcdef").err().map(|e| e.0),
            Some(1)
        );
        assert_eq!(Tokens::parse("\nfleet short").err().map(|e| e.0), Some(2));
        assert_eq!(Tokens::parse("fleet a b c").err().map(|e| e.0), Some(1));
        let dup = "fleet x0123456789abcdef\nread x0123456789abcdef\n";
        assert_eq!(Tokens::parse(dup).err().map(|e| e.0), Some(2));
        assert!(Tokens::parse("# nothing\n").is_err());
    }

    #[test]
    fn a_client_takes_the_first_token_of_each_role() {
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("tokens");
        let text = "read r0123456789abcdef\nfleet f0123456789abcdef\nrequests q0123456789abcdef\nread s0123456789abcdef\n";
        std::fs::write(&path, text).expect("write");
        let c = ClientTokens::read(&path).expect("tokens");
        assert_eq!(
            (c.fleet.as_str(), c.requests.as_str(), c.read.as_str()),
            (
                "f0123456789abcdef",
                "q0123456789abcdef",
                "r0123456789abcdef"
            )
        );
        std::fs::write(&path, "fleet f0123456789abcdef\n").expect("write");
        let e = ClientTokens::read(&path).err().map(|e| e.to_string());
        assert!(
            e.as_deref().is_some_and(|e| e.contains("`requests` token")),
            "{e:?}"
        );
    }
}
