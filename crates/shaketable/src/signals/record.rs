//! Earthquake records: PEER NGA .AT2 and plain one/two-column text readers.
