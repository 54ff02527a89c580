//! Numbers from CSV text: rows of comma-separated floats, parsed in one pass.
//!
//! Only the numeric core of reading a recording runs here; the Python side owns the file, the
//! header and the messages (on any problem it re-reads the lines one by one to name the line).
//! A large file is cut at line ends into one piece a core; the pieces' rows, in order, are the
//! rows of the whole.

use crate::parallel::{cores, map_jobs};

/// Bytes of text from which the parse is spread over the cores: a few milliseconds of work,
/// against tens of µs to start a thread.
const PARALLEL_BYTES: usize = 1 << 20;

/// The floats of `text`, data lines only (no header), each exactly `fields` comma-separated
/// numbers, row after row; None when any line is not (a field that is not a number, a digit
/// separator, a wrong field count, an empty line). Lines end with "\n"; spaces, tabs and a
/// "\r" around a field are ignored, as Python's `float` ignores them.
pub fn parse_rows(text: &str, fields: usize) -> Option<Vec<f64>> {
    let pieces = if text.len() >= PARALLEL_BYTES {
        cores()
    } else {
        1
    };
    parse_pieces(text, fields, pieces)
}

/// `parse_rows`, with the text cut into up to `pieces` runs of whole lines parsed as
/// separate jobs. A cut drops the "\n" it falls on, so each line is in exactly one piece and
/// an empty line stays an empty line (an empty piece is one, and is refused).
fn parse_pieces(text: &str, fields: usize, pieces: usize) -> Option<Vec<f64>> {
    let mut bounds = vec![0];
    for k in 1..pieces {
        let from = (text.len() * k / pieces).max(*bounds.last().expect("not empty"));
        // By bytes: `from` need not fall on a character boundary, a "\n" always does.
        match text.as_bytes()[from..].iter().position(|&b| b == b'\n') {
            Some(i) => bounds.push(from + i + 1),
            None => break,
        }
    }
    bounds.push(text.len() + 1);
    let runs: Vec<&str> = bounds.windows(2).map(|w| &text[w[0]..w[1] - 1]).collect();
    let parsed: Option<Vec<Vec<f64>>> =
        map_jobs(runs.len(), runs.len() > 1, |k| parse_lines(runs[k], fields))
            .into_iter()
            .collect();
    let mut parsed = parsed?.into_iter();
    let mut out = parsed.next().expect("at least one piece");
    for piece in parsed {
        out.extend(piece);
    }
    Some(out)
}

/// `parse_rows` of one run of lines, on this thread.
fn parse_lines(text: &str, fields: usize) -> Option<Vec<f64>> {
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

    /// Lines of `fields` numbers, with now and then a line that is off: an empty one, one
    /// field short, a word, a non-ASCII character (so a cut can fall inside one), CRLF.
    fn random_text(seed: u64, lines: usize, fields: usize, flaws: bool) -> String {
        let mut u = crate::test_rng::uniform(seed);
        let mut text = String::new();
        for i in 0..lines {
            if i > 0 {
                text.push_str(if u() < 0.1 { "\r\n" } else { "\n" });
            }
            let c = if flaws { u() } else { 1.0 };
            if c < 0.01 {
                continue; // an empty line
            }
            let n = if c < 0.02 { fields - 1 } else { fields };
            let row: Vec<String> = (0..n)
                .map(|_| match u() {
                    v if v < 0.01 && flaws => "x\u{e9}".to_string(),
                    v if v < 0.05 => " nan".to_string(),
                    v => format!("{:?}", 2.0 * v - 1.0),
                })
                .collect();
            text.push_str(&row.join(","));
        }
        text
    }

    fn bits(v: &Option<Vec<f64>>) -> Option<Vec<u64>> {
        v.as_ref().map(|v| v.iter().map(|x| x.to_bits()).collect())
    }

    #[test]
    fn cutting_the_text_into_pieces_changes_nothing() {
        for seed in 1..200u64 {
            let flaws = seed % 3 == 0;
            let lines = 1 + (seed as usize * 7) % 60;
            let text = random_text(seed, lines, 3, flaws);
            let whole = parse_lines(&text, 3);
            if !flaws {
                assert_eq!(whole.as_ref().map(Vec::len), Some(3 * lines), "{text:?}");
            }
            for pieces in 1..9 {
                assert_eq!(
                    bits(&parse_pieces(&text, 3, pieces)),
                    bits(&whole),
                    "{pieces} pieces of {text:?}"
                );
            }
        }
        // The cut falling on the newline of an empty line, or just before a last empty line;
        // and proportional cut points inside every byte of two-byte characters.
        let wide = "\u{e9}\u{e9}\n".repeat(7);
        for text in [
            "1\n\n2",
            "1\n2\n",
            "1\n\n",
            "\n1",
            "1\n2\n3\n4",
            wide.trim_end(),
        ] {
            for pieces in 1..30 {
                assert_eq!(
                    parse_pieces(text, 1, pieces),
                    parse_lines(text, 1),
                    "{text:?}"
                );
            }
        }
    }

    #[test]
    fn a_large_text_is_parsed_in_pieces_to_the_same_rows() {
        let text = random_text(7, 40_000, 4, false);
        assert!(text.len() >= PARALLEL_BYTES);
        let rows = parse_rows(&text, 4);
        assert_eq!(bits(&rows), bits(&parse_lines(&text, 4)));
        assert_eq!(rows.map(|r| r.len()), Some(4 * 40_000));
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
