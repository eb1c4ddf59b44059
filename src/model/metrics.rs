//! OWNER: lead. (in progress)
