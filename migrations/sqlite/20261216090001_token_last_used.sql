-- When each token was last used (issue 16 item 6), shown in the token list so an admin
-- can see which tokens are still in use before revoking one.
--
-- Written at most once a minute per token (`auth::tokens::LAST_USED_EVERY`): the update
-- runs only when the stored time is older than that, so a token that makes a thousand
-- reads a second still costs one small write a minute, not a write per read. NULL: not
-- used since this column was added. A web session's requests count as uses of the token
-- it was signed in with.
ALTER TABLE tokens ADD COLUMN last_used_at TEXT;
