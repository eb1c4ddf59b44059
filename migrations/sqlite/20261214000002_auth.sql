-- Access (issue 6): API tokens and the web sessions signed in with them.
--
-- Secrets are never stored: a token (`hb_` + 64 hex digits, 32 random bytes) and a session
-- id (64 hex digits) are kept as the hex SHA-256 of their text. Both are high-entropy
-- random values, so a fast hash is enough: nobody can guess an input for a digest taken
-- from a copied database (a slow KDF protects low-entropy passwords, which these are not).

CREATE TABLE tokens (
    id          TEXT NOT NULL PRIMARY KEY,
    -- chosen by whoever made it ("ci", "front desk"); unique among tokens not revoked
    name        TEXT NOT NULL,
    role        TEXT NOT NULL CHECK (role IN ('viewer', 'editor', 'admin')),
    -- hex SHA-256 of the token's text
    token_hash  TEXT NOT NULL UNIQUE,
    created_at  TEXT NOT NULL,
    -- set when revoked; a revoked token and its sessions no longer sign anyone in
    revoked_at  TEXT
) STRICT;

CREATE UNIQUE INDEX tokens_active_name ON tokens (name) WHERE revoked_at IS NULL;

-- A web session: made by signing in with a token on /login, ended by /logout, by its
-- expiry, or by revoking its token. Its role is its token's (read at every request).
CREATE TABLE sessions (
    -- hex SHA-256 of the session id the cookie carries
    id_hash     TEXT NOT NULL PRIMARY KEY,
    token_id    TEXT NOT NULL REFERENCES tokens (id) ON DELETE CASCADE,
    created_at  TEXT NOT NULL,
    expires_at  TEXT NOT NULL
) STRICT;

CREATE INDEX sessions_by_token ON sessions (token_id);
CREATE INDEX sessions_by_expiry ON sessions (expires_at);
