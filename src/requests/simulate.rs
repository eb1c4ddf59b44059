//! `/simulate` request and response (see API.md). OWNER: helper.
