//! The PLY header: `ply`, `format`, `comment`/`obj_info`, `element`, `property`, `end_header`.

use super::{IntType, PlyEncoding, ScalarType};
use crate::io::text::{expect_token, parse_u64, show, tokens, Lines};
use crate::io::{Format, Location, ReadError};

const FORMAT: Format = Format::Ply;

/// One property of an element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Property {
    /// `property <type> <name>`.
    Scalar { name: Vec<u8>, ty: ScalarType },
    /// `property list <count type> <item type> <name>`.
    List {
        name: Vec<u8>,
        count: IntType,
        item: IntType,
    },
}

impl Property {
    /// The property name.
    pub(super) fn name(&self) -> &[u8] {
        match self {
            Property::Scalar { name, .. } | Property::List { name, .. } => name,
        }
    }

    /// Fewest bytes the property takes in a binary record (an empty list: its count).
    fn min_binary_size(&self) -> u64 {
        match self {
            Property::Scalar { ty, .. } => ty.size() as u64,
            Property::List { count, .. } => count.size() as u64,
        }
    }
}

/// `element <name> <count>` and its properties.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Element {
    pub(super) name: Vec<u8>,
    pub(super) count: u64,
    pub(super) properties: Vec<Property>,
    /// Header line of the `element` keyword.
    pub(super) line: usize,
}

impl Element {
    /// The element name for messages.
    pub(super) fn display_name(&self) -> String {
        show(&self.name)
    }

    /// Index of the property called `name`.
    pub(super) fn property(&self, name: &[u8]) -> Option<usize> {
        self.properties.iter().position(|p| p.name() == name)
    }

    /// Fewest bytes one record takes: binary sizes, or for ascii one token and one
    /// separator per property.
    fn min_record_size(&self, encoding: PlyEncoding) -> u64 {
        match encoding {
            PlyEncoding::Ascii => 2 * self.properties.len() as u64,
            _ => self.properties.iter().map(Property::min_binary_size).sum(),
        }
    }
}

/// A parsed header and where the body starts.
#[derive(Debug)]
pub(super) struct Header {
    pub(super) encoding: PlyEncoding,
    pub(super) elements: Vec<Element>,
    /// Byte offset of the body.
    pub(super) body_offset: usize,
    /// Line number of the first body line (for ascii).
    pub(super) body_line: usize,
}

/// Parses the header at the start of `bytes`.
pub(super) fn parse_header(bytes: &[u8]) -> Result<Header, ReadError> {
    let mut lines = Lines::new(bytes);
    if lines.next().map(|(_, l)| l.trim_ascii_end()) != Some(b"ply") {
        return Err(syntax(
            1,
            "not a PLY file: the first line must be `ply`".into(),
        ));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some((line, content)) = lines.next() else {
            return Err(ReadError::Truncated {
                format: FORMAT,
                at: Location::Line(lines.next_number()),
                expected: "the header (no `end_header` line)".to_string(),
            });
        };
        let mut words = tokens(content);
        match words.next() {
            None | Some(b"comment" | b"obj_info") => {}
            Some(b"format") => encoding = Some(parse_format(words, line)?),
            Some(b"element") => elements.push(parse_element(words, line)?),
            Some(b"property") => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| syntax(line, "`property` before any `element`".into()))?;
                element.properties.push(parse_property(words, line)?);
            }
            Some(b"end_header") => {
                let encoding = encoding
                    .ok_or_else(|| syntax(line, "the header has no `format` line".into()))?;
                let header = Header {
                    encoding,
                    elements,
                    body_offset: lines.offset(),
                    body_line: lines.next_number(),
                };
                check_counts_fit(&header, bytes.len())?;
                return Ok(header);
            }
            Some(other) => {
                return Err(syntax(
                    line,
                    format!("unknown header keyword `{}`", show(other)),
                ))
            }
        }
    }
}

/// A header syntax error on `line`.
fn syntax(line: usize, message: String) -> ReadError {
    ReadError::Syntax {
        format: FORMAT,
        line,
        message,
    }
}

/// `format <encoding> 1.0`.
fn parse_format<'a>(
    mut words: impl Iterator<Item = &'a [u8]>,
    line: usize,
) -> Result<PlyEncoding, ReadError> {
    let keyword = expect_token(&mut words, "the encoding", FORMAT, line)?;
    let encoding = PlyEncoding::from_keyword(keyword).ok_or_else(|| ReadError::Unsupported {
        format: FORMAT,
        at: Location::Line(line),
        message: format!("encoding `{}`", show(keyword)),
    })?;
    let version = expect_token(&mut words, "the version", FORMAT, line)?;
    if version != b"1.0" && version != b"1" {
        return Err(ReadError::Unsupported {
            format: FORMAT,
            at: Location::Line(line),
            message: format!("version `{}` (only 1.0 exists)", show(version)),
        });
    }
    Ok(encoding)
}

/// `element <name> <count>`.
fn parse_element<'a>(
    mut words: impl Iterator<Item = &'a [u8]>,
    line: usize,
) -> Result<Element, ReadError> {
    let name = expect_token(&mut words, "the element name", FORMAT, line)?;
    let count = expect_token(&mut words, "the element count", FORMAT, line)?;
    Ok(Element {
        name: name.to_vec(),
        count: parse_u64(count, "the element count", FORMAT, line)?,
        properties: Vec::new(),
        line,
    })
}

/// `property <type> <name>` or `property list <count type> <item type> <name>`.
fn parse_property<'a>(
    mut words: impl Iterator<Item = &'a [u8]>,
    line: usize,
) -> Result<Property, ReadError> {
    let ty = expect_token(&mut words, "the property type", FORMAT, line)?;
    if ty != b"list" {
        let ty = parse_type(ty, line)?;
        let name = expect_token(&mut words, "the property name", FORMAT, line)?;
        return Ok(Property::Scalar {
            name: name.to_vec(),
            ty,
        });
    }
    let count = parse_int_type(
        expect_token(&mut words, "the list count type", FORMAT, line)?,
        line,
    )?;
    let item = parse_int_type(
        expect_token(&mut words, "the list item type", FORMAT, line)?,
        line,
    )?;
    let name = expect_token(&mut words, "the property name", FORMAT, line)?;
    Ok(Property::List {
        name: name.to_vec(),
        count,
        item,
    })
}

/// A scalar type name.
fn parse_type(name: &[u8], line: usize) -> Result<ScalarType, ReadError> {
    ScalarType::from_name(name)
        .ok_or_else(|| syntax(line, format!("unknown property type `{}`", show(name))))
}

/// An integer type name (list counts and items must be integers).
fn parse_int_type(name: &[u8], line: usize) -> Result<IntType, ReadError> {
    match parse_type(name, line)? {
        ScalarType::Int(int) => Ok(int),
        _ => Err(ReadError::Unsupported {
            format: FORMAT,
            at: Location::Line(line),
            message: format!("list with `{}` counts or items", show(name)),
        }),
    }
}

/// Rejects element counts the body cannot hold, before anything is allocated: elements are
/// taken in order at their smallest record size, and the first whose records no longer fit is
/// reported.
fn check_counts_fit(header: &Header, file_len: usize) -> Result<(), ReadError> {
    let body = (file_len - header.body_offset.min(file_len)) as u64;
    let available = match header.encoding {
        PlyEncoding::Ascii => body + 1, // the last line may lack its newline
        _ => body,
    };
    let mut used: u64 = 0;
    for element in &header.elements {
        let size = element.min_record_size(header.encoding);
        if size == 0 {
            continue;
        }
        let left = available.saturating_sub(used);
        let max = left / size;
        if element.count > max {
            return Err(ReadError::CountTooLarge {
                format: FORMAT,
                at: Location::Line(element.line),
                what: format!("`{}` elements", element.display_name()),
                declared: element.count,
                max,
            });
        }
        used += element.count * size;
    }
    Ok(())
}
