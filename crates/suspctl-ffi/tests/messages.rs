//! Every table error's C code and message: the message is the core's
//! `TableError::reason`, so the two cannot drift; every code is distinct.

use std::ffi::CStr;
use suspctl_core::table::TableError;
use suspctl_ffi::{
    suspctl_error_message, table_error_code, SUSPCTL_ERR_NOT_LOADED, SUSPCTL_ERR_NULL, SUSPCTL_OK,
};

fn message(code: i32) -> &'static str {
    // SAFETY: suspctl_error_message returns a static NUL-terminated string for every code.
    unsafe { CStr::from_ptr(suspctl_error_message(code)) }
        .to_str()
        .expect("ASCII")
}

#[test]
fn table_error_codes_are_distinct_and_carry_the_cores_reason() {
    let all = [
        TableError::Truncated,
        TableError::TrailingBytes,
        TableError::BadMagic,
        TableError::UnsupportedVersion(1),
        TableError::FloatType {
            expected: 4,
            found: 8,
        },
        TableError::UnsupportedKind(9),
        TableError::BadDimensions,
        TableError::Reserved,
        TableError::Checksum {
            stored: 1,
            computed: 2,
        },
        TableError::Misaligned,
        TableError::BadValue("x"),
        TableError::ValveMap(suspctl_core::Error::NoRegions),
    ];
    let mut codes: Vec<i32> = all.iter().map(|e| table_error_code(*e)).collect();
    for (e, c) in all.iter().zip(&codes) {
        assert!(*c < SUSPCTL_ERR_NOT_LOADED, "{e:?}: {c}");
        assert_eq!(message(*c), e.reason(), "{e:?}");
    }
    codes.extend([SUSPCTL_OK, SUSPCTL_ERR_NULL, SUSPCTL_ERR_NOT_LOADED]);
    let n = codes.len();
    codes.sort_unstable();
    codes.dedup();
    assert_eq!(codes.len(), n);
    assert_eq!(message(12345), "unknown error code");
}
