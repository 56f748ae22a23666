//! Result files (docs/choices.md §4): tidy CSV and JSON/TOML text, each written atomically (a temporary file
//! in the same directory, then a rename), so an interrupted run leaves no partial file behind.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::error::ReportError;

/// A table: header and rows of cells.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(header: &[&str]) -> Self {
        Self { header: header.iter().map(|s| s.to_string()).collect(), rows: Vec::new() }
    }

    /// Appends a row (must match the header's length).
    pub fn push(&mut self, row: Vec<String>) {
        assert_eq!(row.len(), self.header.len(), "row length matches the header");
        self.rows.push(row);
    }

    /// The table as CSV text.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.header).expect("writing to memory");
        for row in &self.rows {
            w.write_record(row).expect("writing to memory");
        }
        String::from_utf8(w.into_inner().expect("writing to memory")).expect("CSV of UTF-8 cells")
    }

    /// Parses CSV text.
    pub fn parse(text: &str) -> Result<Self, ReportError> {
        let bad = |e: csv::Error| ReportError::table("CSV text", e);
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let header = r.headers().map_err(bad)?.iter().map(String::from).collect();
        let rows = r
            .records()
            .map(|rec| rec.map(|rec| rec.iter().map(String::from).collect()))
            .collect::<Result<_, _>>()
            .map_err(bad)?;
        Ok(Self { header, rows })
    }

    /// Reads a CSV file.
    pub fn read(path: &Path) -> Result<Self, ReportError> {
        let read = |e| ReportError::Read { path: path.to_path_buf(), source: std::sync::Arc::new(e) };
        let bytes = read_result(path).map_err(read)?;
        let text =
            String::from_utf8(bytes).map_err(|e| read(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        Self::parse_file(path, &text)
    }

    /// Parses the text of the CSV file `path`, naming the file in an error.
    pub fn parse_file(path: &Path, text: &str) -> Result<Self, ReportError> {
        Self::parse(text).map_err(|e| match e {
            ReportError::Table { reason, .. } => ReportError::table(path.display().to_string(), reason),
            other => other,
        })
    }
}

/// Formats a number for result files: Rust's shortest round-trip form, identical on every
/// platform and thread count.
pub fn num(x: f64) -> String {
    format!("{x}")
}

/// A number in a result file's form ([`num`]) for serde rows: `Num(1.0)` is written `1`, as
/// every hand-built table writes it, and read back exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl serde::Serialize for Num {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(&self.0)
    }
}

impl<'de> serde::Deserialize<'de> for Num {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        f64::deserialize(deserializer).map(Num)
    }
}

/// The suffix of a result file kept gzip-compressed (the decisive runs' trials, docs/choices.md §4).
pub const COMPRESSED_SUFFIX: &str = ".gz";

/// The contents of the result file `path`, or, when it is absent, of its gzip-compressed copy
/// `path.gz`, decompressed: every reader of result files (merge, regress, the claims) takes
/// either form, and a manifest's digest is always of the uncompressed bytes.
pub fn read_result(path: &Path) -> std::io::Result<Vec<u8>> {
    match fs::read(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let mut compressed = path.as_os_str().to_owned();
            compressed.push(COMPRESSED_SUFFIX);
            let file = fs::File::open(&compressed).map_err(|_| {
                std::io::Error::new(e.kind(), format!("{e}, and neither is its compressed copy {COMPRESSED_SUFFIX}"))
            })?;
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(file), &mut bytes).map_err(|gz| {
                std::io::Error::new(
                    gz.kind(),
                    format!("{} is not a readable gzip file: {gz}", Path::new(&compressed).display()),
                )
            })?;
            Ok(bytes)
        }
        other => other,
    }
}

/// A file's digest for the manifest of its directory: FNV-1a over its bytes (64 bits, hex). It
/// catches truncation and accidental edits; it is not a defence against a forger.
pub fn digest(bytes: &[u8]) -> String {
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
    format!("fnv1a64:{hash:016x}")
}

/// Writes `contents` to `path` atomically.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp: PathBuf = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// A run's output directory: created when the first file is written, after all validation.
pub struct OutputDir {
    dir: PathBuf,
    made: Vec<PathBuf>,
}

impl OutputDir {
    /// Creates the directory (and its parents). A failure removes the directories it made, so a
    /// path that cannot be made (a name too long, say) leaves no empty parent behind.
    pub fn create(dir: &Path) -> std::io::Result<Self> {
        // The directories missing now, deepest first.
        let made: Vec<PathBuf> = dir
            .ancestors()
            .take_while(|p| !p.as_os_str().is_empty() && fs::symlink_metadata(p).is_err())
            .map(Path::to_path_buf)
            .collect();
        if let Err(e) = fs::create_dir_all(dir) {
            made.iter().for_each(|d| drop(fs::remove_dir(d)));
            return Err(e);
        }
        Ok(Self { dir: dir.to_path_buf(), made })
    }

    /// Removes the directories [`OutputDir::create`] made, deepest first, as far as they are
    /// empty: what a run that failed before writing anything calls.
    pub fn remove_if_empty(&self) {
        self.made.iter().for_each(|d| drop(fs::remove_dir(d)));
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Writes file `name` atomically.
    pub fn write(&self, name: &str, contents: &[u8]) -> std::io::Result<()> {
        write_atomic(&self.dir.join(name), contents)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_digest_is_fnv1a_and_changes_when_a_file_is_cut() {
        assert_eq!(digest(b""), "fnv1a64:cbf29ce484222325");
        assert_eq!(digest(b"a"), "fnv1a64:af63dc4c8601ec8c");
        assert_ne!(digest(b"h\n1\n2\n"), digest(b"h\n1\n"));
    }

    #[test]
    fn a_result_file_is_read_plain_or_from_its_gzip_copy_and_an_absent_one_names_both() {
        let dir = std::env::temp_dir().join(format!("activepi-read-result-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let text = b"a,b\n1,2\n";
        fs::write(dir.join("plain.csv"), text).unwrap();
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        gz.write_all(text).unwrap();
        fs::write(dir.join("packed.csv.gz"), gz.finish().unwrap()).unwrap();
        fs::write(dir.join("broken.csv.gz"), b"not gzip").unwrap();
        assert_eq!(read_result(&dir.join("plain.csv")).unwrap(), text);
        assert_eq!(read_result(&dir.join("packed.csv")).unwrap(), text);
        assert_eq!(Table::read(&dir.join("packed.csv")).unwrap().rows, vec![vec!["1", "2"]]);
        let absent = read_result(&dir.join("absent.csv")).unwrap_err();
        assert!(absent.kind() == std::io::ErrorKind::NotFound && absent.to_string().contains(".gz"), "{absent}");
        let broken = read_result(&dir.join("broken.csv")).unwrap_err().to_string();
        assert!(broken.contains("broken.csv.gz is not a readable gzip file"), "{broken}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
