//! Numbers from CSV text: rows of comma-separated floats, parsed in one pass.
//!
//! Only the numeric core of reading a recording runs here; the Python side owns the file, the
//! header and the messages (on any problem it re-reads the lines one by one to name the line).

/// The floats of `text`, data lines only (no header), each exactly `fields` comma-separated
/// numbers, row after row; None when any line is not (a field that is not a number, a digit
/// separator, a wrong field count, an empty line). Lines end with "\n"; spaces, tabs and a
/// "\r" around a field are ignored, as Python's `float` ignores them.
pub fn parse_rows(text: &str, fields: usize) -> Option<Vec<f64>> {
    if fields == 0 || text.is_empty() {
        return None;
    }
    let mut out = Vec::with_capacity(text.len() / 6);
    for line in text.split('\n') {
        let mut count = 0;
        for field in line.split(',') {
            let f = field.trim_matches(|c| c == ' ' || c == '\t' || c == '\r');
            // Rust's parser takes no digit separators and no empty fields; "nan" and "inf"
            // (any case) are numbers, as for Python.
            out.push(f.parse::<f64>().ok()?);
            count += 1;
        }
        if count != fields {
            return None;
        }
    }
    Some(out)
}

/// The rows of a file's data lines: the bytes from `start` on (after the header), trailing
/// blank lines ignored; None as for [`parse_rows`], or when the bytes are not UTF-8 text.
pub fn parse_data(bytes: &[u8], start: usize, fields: usize) -> Option<Vec<f64>> {
    let text = std::str::from_utf8(bytes.get(start..)?).ok()?;
    parse_rows(text.trim_end(), fields)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_of_numbers_in_order() {
        let v = parse_rows("0,0.5,-1\n1e-3, 2 ,3.25\r\n.5,5.,-0", 3).unwrap();
        assert_eq!(v, vec![0.0, 0.5, -1.0, 1e-3, 2.0, 3.25, 0.5, 5.0, -0.0]);
    }

    #[test]
    fn non_finite_words_are_numbers() {
        let v = parse_rows("nan,inf,-inf,Infinity", 4).unwrap();
        assert!(v[0].is_nan() && v[1] == f64::INFINITY && v[2] == f64::NEG_INFINITY);
        assert_eq!(v[3], f64::INFINITY);
    }

    #[test]
    fn shortest_round_trip_strings_parse_back_exactly() {
        for x in [0.1, 1.0 / 3.0, 5e-324, 1.7976931348623157e308, -2.5e-17] {
            let s = format!("{x:?},{x:e}");
            assert_eq!(parse_rows(&s, 2).unwrap(), vec![x, x]);
        }
    }

    #[test]
    fn data_after_the_header_with_trailing_blank_lines() {
        let file = b"t,x\r\n0,1\r\n2,3\r\n\r\n  \n";
        assert_eq!(parse_data(file, 5, 2).unwrap(), vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(parse_data(b"t,x\n0,\xff", 4, 2), None); // not UTF-8
        assert_eq!(parse_data(b"t,x\n", 4, 2), None); // no data
        assert_eq!(parse_data(b"t,x", 9, 2), None); // start past the end
    }

    #[test]
    fn anything_off_gives_none() {
        for bad in [
            "1,2\n3",     // a short line
            "1,2\n3,4,5", // a long line
            "1,2\n\n3,4", // an empty line
            "1,x",        // not a number
            "1,1_000",    // a digit separator
            "1,",         // an empty field
            "",           // nothing
            "1,2\n",      // a final empty line (the caller strips trailing ones)
        ] {
            assert_eq!(parse_rows(bad, 2), None, "{bad:?}");
        }
    }
}
