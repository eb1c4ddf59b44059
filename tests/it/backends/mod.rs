//! What the two database backends must agree on beyond the API suite (which runs on both):
//! the jobs across nodes, the writes (NULL floats, abandoned writers, durability, the
//! write-ahead log, large rows), and a server that cannot be reached.

mod jobs;
mod unreachable;
mod writes;
