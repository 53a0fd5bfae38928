//! A stable text form of the IR for snapshots and `mtlc debug ir` (owned by the front end).
