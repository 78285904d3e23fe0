//! Matrix Market (`.mtx`) coordinate files: export (`real general`) and import (`real` or
//! `integer`, `general` or `symmetric`).
//!
//! Hand-written because sprs 0.11's reader panics on an out-of-range index ("row indices should
//! be within shape") instead of returning an error; here every malformed file gives a
//! [`MatrixMarketError`] naming the line.

use crate::{CsrMatrix, CsrView};
use std::io::{BufWriter, Write};
use std::path::Path;
use thiserror::Error;

/// Matrix Market import or export failed.
#[derive(Debug, Error)]
pub enum MatrixMarketError {
    /// Reading or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a Matrix Market matrix this reader supports.
    #[error("{path}: line {line}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl CsrView<'_> {
    /// Writes the matrix as `coordinate real general` (1-based indices; values printed with
    /// Rust's shortest round-trip formatting, so reading gives back the same bits). Explicit
    /// zeros are written too, keeping the pattern.
    pub fn write_matrix_market(&self, path: impl AsRef<Path>) -> Result<(), MatrixMarketError> {
        let path = path.as_ref();
        let io = |source| MatrixMarketError::Io {
            path: path.display().to_string(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        self.write_matrix_market_to(file).map_err(io)
    }

    /// [`CsrView::write_matrix_market`] into any writer (buffered here).
    pub fn write_matrix_market_to(&self, w: impl Write) -> std::io::Result<()> {
        let mut w = BufWriter::new(w);
        writeln!(w, "%%MatrixMarket matrix coordinate real general")?;
        writeln!(w, "% written by quadfit")?;
        writeln!(w, "{} {} {}", self.nrows(), self.ncols(), self.nnz())?;
        for i in 0..self.nrows() {
            let (cols, vals) = self.row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                writeln!(w, "{} {} {}", i + 1, j + 1, v)?;
            }
        }
        w.flush()
    }
}

/// Whether the entries below the diagonal are mirrored.
#[derive(Clone, Copy, PartialEq)]
enum Symmetry {
    General,
    Symmetric,
}

impl CsrMatrix {
    /// Reads a coordinate Matrix Market file; duplicate entries are summed (as the format
    /// prescribes), `symmetric` files are expanded.
    pub fn read_matrix_market(path: impl AsRef<Path>) -> Result<Self, MatrixMarketError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| MatrixMarketError::Io {
            path: name.clone(),
            source,
        })?;
        parse(&text).map_err(|(line, message)| MatrixMarketError::Parse {
            path: name,
            line,
            message,
        })
    }
}

/// Parses the text of a coordinate file; errors are `(line, message)`.
fn parse(text: &str) -> Result<CsrMatrix, (usize, String)> {
    let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l.trim()));
    let (_, header) = lines.next().ok_or((1, "empty file".to_string()))?;
    let symmetry = parse_header(header).map_err(|m| (1, m))?;
    let mut data = lines.filter(|(_, l)| !l.is_empty() && !l.starts_with('%'));
    let (size_line, size) = data.next().ok_or((1, "missing size line".to_string()))?;
    let dims: Vec<usize> = size
        .split_whitespace()
        .map(|t| t.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| (size_line, format!("bad size line `{size}`")))?;
    let [nrows, ncols, nnz] = dims[..] else {
        return Err((
            size_line,
            "the size line needs rows, columns, entries".into(),
        ));
    };
    if nnz > text.len() / 6 + 1 {
        return Err((
            size_line,
            format!("{nnz} entries cannot fit in {} bytes", text.len()),
        ));
    }
    let mut triplets = Vec::with_capacity(nnz);
    for (line, entry) in data.by_ref().take(nnz) {
        let (i, j, v) = parse_entry(entry, nrows, ncols).map_err(|m| (line, m))?;
        triplets.push((i, j, v));
        if symmetry == Symmetry::Symmetric && i != j {
            triplets.push((j, i, v));
        }
    }
    if triplets.len() < nnz {
        return Err((
            size_line,
            format!("the size line announces {nnz} entries, the file has fewer"),
        ));
    }
    if let Some((line, _)) = data.next() {
        return Err((line, format!("more than the {nnz} entries announced")));
    }
    Ok(from_triplets(nrows, ncols, triplets))
}

fn parse_header(header: &str) -> Result<Symmetry, String> {
    let words: Vec<String> = header.split_whitespace().map(str::to_lowercase).collect();
    let w: Vec<&str> = words.iter().map(String::as_str).collect();
    match w[..] {
        ["%%matrixmarket", "matrix", "coordinate", "real" | "integer", sym] => match sym {
            "general" => Ok(Symmetry::General),
            "symmetric" => Ok(Symmetry::Symmetric),
            other => Err(format!("unsupported symmetry `{other}`")),
        },
        _ => Err(format!(
            "expected `%%MatrixMarket matrix coordinate real general|symmetric`, found `{header}`"
        )),
    }
}

fn parse_entry(entry: &str, nrows: usize, ncols: usize) -> Result<(usize, usize, f64), String> {
    let t: Vec<&str> = entry.split_whitespace().collect();
    let [i, j, v] = t[..] else {
        return Err(format!("expected `row column value`, found `{entry}`"));
    };
    let index = |s: &str, n: usize, what: &str| match s.parse::<usize>() {
        Ok(k) if (1..=n).contains(&k) => Ok(k - 1),
        _ => Err(format!("{what} index `{s}` is not in 1..={n}")),
    };
    let value: f64 = v.parse().map_err(|_| format!("bad value `{v}`"))?;
    if !value.is_finite() {
        return Err(format!("non-finite value `{v}`"));
    }
    Ok((index(i, nrows, "row")?, index(j, ncols, "column")?, value))
}

/// CSR from triplets: sorted by (row, column), duplicates summed.
fn from_triplets(nrows: usize, ncols: usize, mut t: Vec<(usize, usize, f64)>) -> CsrMatrix {
    t.sort_by_key(|&(i, j, _)| (i, j));
    let mut row_ptr = vec![0usize; nrows + 1];
    let mut col_idx: Vec<usize> = Vec::with_capacity(t.len());
    let mut values: Vec<f64> = Vec::with_capacity(t.len());
    let mut last = None;
    for (i, j, v) in t {
        if last == Some((i, j)) {
            *values.last_mut().expect("a previous entry exists") += v;
            continue;
        }
        last = Some((i, j));
        row_ptr[i + 1] += 1;
        col_idx.push(j);
        values.push(v);
    }
    for i in 0..nrows {
        row_ptr[i + 1] += row_ptr[i];
    }
    CsrMatrix::try_new(nrows, ncols, row_ptr, col_idx, values)
        .expect("sorted, deduplicated, in-range triplets form a valid CSR matrix")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_files_are_expanded_and_duplicates_summed() {
        let m = parse(
            "%%MatrixMarket matrix coordinate real symmetric\n% c\n3 3 3\n1 1 2.0\n3 1 -1.5\n3 1 0.5\n",
        )
        .unwrap();
        assert_eq!(m.view().get(0, 2), -1.0);
        assert_eq!(m.view().get(2, 0), -1.0);
        assert_eq!(m.view().get(0, 0), 2.0);
        assert_eq!(m.view().nnz(), 3);
    }

    #[test]
    fn malformed_files_name_the_line() {
        let cases = [
            ("", 1),
            ("%%MatrixMarket matrix array real general\n2 2\n", 1),
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 1\n3 1 1.0\n",
                3,
            ),
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 nan\n",
                3,
            ),
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 1.0\n",
                2,
            ),
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 1\n2 2 2\n",
                4,
            ),
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 99999999999\n",
                2,
            ),
            ("%%MatrixMarket matrix coordinate real general\n2 x 1\n", 2),
        ];
        for (text, line) in cases {
            assert_eq!(parse(text).unwrap_err().0, line, "{text:?}");
        }
    }
}
