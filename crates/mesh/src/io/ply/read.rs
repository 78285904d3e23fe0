//! The PLY body: one [`Records`] source per encoding, and element readers written once
//! against it.

use super::header::{parse_header, Element, Header, Property};
use super::{IntType, PlyEncoding, ScalarType};
use crate::io::faces::{check_finite, check_vertex_count, checked_index, Triangles};
use crate::io::text::{parse_f64, parse_i64, show, Lines};
use crate::io::{Format, Location, ReadError, ReadMesh};

const FORMAT: Format = Format::Ply;
/// Names of the face-index list in `face` and `tristrips` elements.
const INDEX_LISTS: [&[u8]; 2] = [b"vertex_indices", b"vertex_index"];

/// Reads a PLY file from `bytes`.
pub(crate) fn read(bytes: &[u8]) -> Result<ReadMesh, ReadError> {
    let header = parse_header(bytes)?;
    let roles = header
        .elements
        .iter()
        .map(Role::of)
        .collect::<Result<Vec<_>, _>>()?;
    let vertex_count = declared_vertex_count(&header, &roles)?;
    let body = bytes.get(header.body_offset..).unwrap_or_default();
    match header.encoding {
        PlyEncoding::Ascii => {
            let mut source = AsciiRecords::new(body, header.body_line);
            read_body(&mut source, &header, &roles, vertex_count)
        }
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
            let big_endian = header.encoding == PlyEncoding::BinaryBigEndian;
            let mut source = BinaryRecords::new(bytes, header.body_offset, big_endian);
            let mut mesh = read_body(&mut source, &header, &roles, vertex_count)?;
            let trailing = source.remaining();
            if trailing > 0 {
                mesh.report.ignore("trailing bytes", trailing as u64);
            }
            Ok(mesh)
        }
    }
}

/// What the reader does with an element.
enum Role {
    /// `vertex`: property indices of `x`, `y`, `z`.
    Vertex([usize; 3]),
    /// `face`: property index of the index list.
    Faces(usize),
    /// `tristrips`: property index of the index list.
    Strips(usize),
    /// Anything else.
    Skip,
}

impl Role {
    /// The role of `element`, checking that it has the properties the role needs.
    fn of(element: &Element) -> Result<Role, ReadError> {
        match element.name.as_slice() {
            b"vertex" => Ok(Role::Vertex(coordinate_properties(element)?)),
            b"face" => Ok(Role::Faces(index_list(element)?)),
            b"tristrips" => Ok(Role::Strips(index_list(element)?)),
            _ => Ok(Role::Skip),
        }
    }
}

/// Property indices of the scalar properties `x`, `y`, `z`.
fn coordinate_properties(element: &Element) -> Result<[usize; 3], ReadError> {
    let mut indices = [0; 3];
    for (index, name) in indices.iter_mut().zip(["x", "y", "z"]) {
        *index = element
            .property(name.as_bytes())
            .filter(|&i| matches!(element.properties.get(i), Some(Property::Scalar { .. })))
            .ok_or_else(|| unsupported(element, format!("no scalar property `{name}`")))?;
    }
    Ok(indices)
}

/// Property index of the `vertex_indices` (or `vertex_index`) list.
fn index_list(element: &Element) -> Result<usize, ReadError> {
    INDEX_LISTS
        .iter()
        .filter_map(|name| element.property(name))
        .find(|&i| matches!(element.properties.get(i), Some(Property::List { .. })))
        .ok_or_else(|| unsupported(element, "no `vertex_indices` list".to_string()))
}

/// An `Unsupported` error on the header line of `element`.
fn unsupported(element: &Element, what: String) -> ReadError {
    ReadError::Unsupported {
        format: FORMAT,
        at: Location::Line(element.line),
        message: format!("element `{}` has {what}", element.display_name()),
    }
}

/// The vertex count of the (single) `vertex` element, 0 without one.
fn declared_vertex_count(header: &Header, roles: &[Role]) -> Result<usize, ReadError> {
    let mut vertex_elements = header
        .elements
        .iter()
        .zip(roles)
        .filter(|(_, role)| matches!(role, Role::Vertex(_)))
        .map(|(element, _)| element);
    let Some(vertices) = vertex_elements.next() else {
        return Ok(0);
    };
    if let Some(second) = vertex_elements.next() {
        return Err(ReadError::Syntax {
            format: FORMAT,
            line: second.line,
            message: "a second `vertex` element".to_string(),
        });
    }
    check_vertex_count(vertices.count, FORMAT, Location::Line(vertices.line))
}

/// Reads all elements in file order.
fn read_body(
    source: &mut impl Records,
    header: &Header,
    roles: &[Role],
    vertex_count: usize,
) -> Result<ReadMesh, ReadError> {
    let mut positions = Vec::new();
    let mut triangles = Triangles::new(FORMAT);
    for (element, role) in header.elements.iter().zip(roles) {
        match role {
            Role::Vertex(xyz) => positions = read_vertices(source, element, *xyz)?,
            Role::Faces(list) => read_faces(source, element, *list, vertex_count, &mut triangles)?,
            Role::Strips(list) => {
                read_strips(source, element, *list, vertex_count, &mut triangles)?
            }
            Role::Skip => {
                source.skip_element(element)?;
                let kind = format!("element {}", element.display_name());
                triangles.report_mut().ignore(&kind, element.count);
            }
        }
    }
    triangles.into_read_mesh(positions)
}

/// Reads the positions of the `vertex` element (count already checked to fit).
fn read_vertices(
    source: &mut impl Records,
    element: &Element,
    xyz: [usize; 3],
) -> Result<Vec<[f64; 3]>, ReadError> {
    let count = check_vertex_count(element.count, FORMAT, Location::Line(element.line))?;
    let mut positions = Vec::with_capacity(count);
    let mut first = 0;
    while first < count {
        // The encoding's fast path takes what it can; the record it stops at (if any) is read
        // here, with every check and message of the general path.
        first += source.plain_positions(element, xyz, count - first, &mut positions);
        if first == count {
            break;
        }
        let vertex = first;
        first += 1;
        source.begin_record(element, vertex)?;
        let mut position = [0.0; 3];
        for (p, property) in element.properties.iter().enumerate() {
            match (property, xyz.iter().position(|&i| i == p)) {
                (Property::Scalar { ty, .. }, Some(axis)) => {
                    if let Some(c) = position.get_mut(axis) {
                        *c = source.float(*ty)?;
                    }
                }
                _ => source.skip_property(property)?,
            }
        }
        source.end_record()?;
        positions.push(check_finite(position, vertex, FORMAT, source.location())?);
    }
    Ok(positions)
}

/// Walks the records of `element`, skipping every property but the index list at position
/// `list`, which `read_list(source, record, location, count_type, item_type)` consumes.
fn for_each_index_list<R: Records>(
    source: &mut R,
    element: &Element,
    list: usize,
    mut read_list: impl FnMut(&mut R, usize, Location, IntType, IntType) -> Result<(), ReadError>,
) -> Result<(), ReadError> {
    for record in 0..element.count as usize {
        read_index_list_record(source, element, list, record, &mut read_list)?;
    }
    Ok(())
}

/// Record `record` of `element` for [`for_each_index_list`].
fn read_index_list_record<R: Records>(
    source: &mut R,
    element: &Element,
    list: usize,
    record: usize,
    mut read_list: impl FnMut(&mut R, usize, Location, IntType, IntType) -> Result<(), ReadError>,
) -> Result<(), ReadError> {
    source.begin_record(element, record)?;
    let at = source.location();
    for (p, property) in element.properties.iter().enumerate() {
        match property {
            Property::List { count, item, .. } if p == list => {
                read_list(source, record, at, *count, *item)?
            }
            _ => source.skip_property(property)?,
        }
    }
    source.end_record()
}

/// Reads the polygons of a `face` element.
fn read_faces(
    source: &mut impl Records,
    element: &Element,
    list: usize,
    vertex_count: usize,
    triangles: &mut Triangles,
) -> Result<(), ReadError> {
    let mut corners = Vec::new();
    let count = element.count as usize;
    let mut first = 0;
    while first < count {
        // As in `read_vertices`: the fast path, then one record the general way.
        first += source.plain_triangles(element, vertex_count, count - first, triangles);
        if first == count {
            break;
        }
        read_index_list_record(
            source,
            element,
            list,
            first,
            |source, face, at, count, item| {
                let len = source.list_len(count, item)?;
                if len < 3 {
                    return Err(source.error(format!(
                        "face {face} has {len} corners, at least 3 are needed"
                    )));
                }
                corners.clear();
                for _ in 0..len {
                    let index = source.int(item)?;
                    corners.push(checked_index(index, vertex_count, face, FORMAT, at)?);
                }
                triangles.push_polygon(&corners, at);
                Ok(())
            },
        )?;
        first += 1;
    }
    Ok(())
}

/// Reads the strips of a `tristrips` element; `-1` ends a strip and starts the next.
fn read_strips(
    source: &mut impl Records,
    element: &Element,
    list: usize,
    vertex_count: usize,
    triangles: &mut Triangles,
) -> Result<(), ReadError> {
    let mut strip = Vec::new();
    for_each_index_list(source, element, list, |source, record, at, count, item| {
        strip.clear();
        for _ in 0..source.list_len(count, item)? {
            match source.int(item)? {
                -1 => {
                    triangles.push_strip(&strip);
                    strip.clear();
                }
                index => strip.push(checked_index(index, vertex_count, record, FORMAT, at)?),
            }
        }
        triangles.push_strip(&strip);
        Ok(())
    })
}

/// Element records in one encoding. Locations are lines for ascii and byte offsets of the
/// record for binary.
trait Records {
    /// Starts record `index` of `element`.
    fn begin_record(&mut self, element: &Element, index: usize) -> Result<(), ReadError>;
    /// Finishes the record (ascii: no values may be left on the line).
    fn end_record(&mut self) -> Result<(), ReadError>;
    /// Reads a scalar as a number.
    fn float(&mut self, ty: ScalarType) -> Result<f64, ReadError>;
    /// Reads an integer.
    fn int(&mut self, ty: IntType) -> Result<i64, ReadError>;
    /// Reads a list length (rejecting negative ones and, in binary, lengths that do not fit).
    fn list_len(&mut self, count: IntType, item: IntType) -> Result<usize, ReadError>;
    /// Skips all records of `element`.
    fn skip_element(&mut self, element: &Element) -> Result<(), ReadError>;
    /// Where the current record starts.
    fn location(&self) -> Location;
    /// A syntax (ascii) or binary error at the current position.
    fn error(&self, message: String) -> ReadError;

    /// Fast path of `vertex` records: appends the positions of up to `count` next records to
    /// `positions` while they are plain (fixed-size, finite, not truncated) and returns how many
    /// it took; the caller reads the record it stopped at the general way. `xyz`: the indices
    /// of the coordinate properties. Default: none.
    fn plain_positions(
        &mut self,
        _element: &Element,
        _xyz: [usize; 3],
        _count: usize,
        _positions: &mut Vec<[f64; 3]>,
    ) -> usize {
        0
    }

    /// Fast path of `face` records, as [`Records::plain_positions`]: takes records while each
    /// is a single list of three distinct in-range indices. Default: none.
    fn plain_triangles(
        &mut self,
        _element: &Element,
        _vertex_count: usize,
        _count: usize,
        _triangles: &mut Triangles,
    ) -> usize {
        0
    }

    /// Skips one property of the current record.
    fn skip_property(&mut self, property: &Property) -> Result<(), ReadError> {
        match property {
            Property::Scalar { ty, .. } => self.float(*ty).map(drop),
            Property::List { count, item, .. } => {
                for _ in 0..self.list_len(*count, *item)? {
                    self.int(*item)?;
                }
                Ok(())
            }
        }
    }
}

/// Ascii records: one line per element, whitespace-separated values.
struct AsciiRecords<'a> {
    lines: Lines<'a>,
    first_line: usize,
    line: usize,
    rest: &'a [u8],
}

impl<'a> AsciiRecords<'a> {
    /// Records of the body `body`, whose first line is line `first_line` of the file.
    fn new(body: &'a [u8], first_line: usize) -> Self {
        Self {
            lines: Lines::new(body),
            first_line,
            line: first_line,
            rest: &[],
        }
    }

    /// File line number of body line `n` (1-based within the body).
    fn file_line(&self, n: usize) -> usize {
        self.first_line + n - 1
    }

    /// The next token of the current line.
    fn token(&mut self, what: &str) -> Result<&'a [u8], ReadError> {
        let trimmed = self.rest.trim_ascii_start();
        let end = trimmed
            .iter()
            .position(|b| b.is_ascii_whitespace())
            .unwrap_or(trimmed.len());
        let (token, rest) = trimmed.split_at(end);
        self.rest = rest;
        if token.is_empty() {
            return Err(self.error(format!("missing {what}")));
        }
        Ok(token)
    }

    /// The next non-blank line, or `Truncated`.
    fn next_line(&mut self, expected: impl FnOnce() -> String) -> Result<(), ReadError> {
        match self.lines.next_content_line(false) {
            Some((n, content)) => {
                self.line = self.file_line(n);
                self.rest = content;
                Ok(())
            }
            None => Err(ReadError::Truncated {
                format: FORMAT,
                at: Location::Line(self.file_line(self.lines.next_number())),
                expected: expected(),
            }),
        }
    }
}

impl Records for AsciiRecords<'_> {
    fn begin_record(&mut self, element: &Element, index: usize) -> Result<(), ReadError> {
        self.next_line(|| record_name(element, index))
    }

    fn end_record(&mut self) -> Result<(), ReadError> {
        match self.rest.trim_ascii() {
            [] => Ok(()),
            extra => Err(self.error(format!(
                "more values than the header declares: `{}`",
                show(extra)
            ))),
        }
    }

    fn float(&mut self, _ty: ScalarType) -> Result<f64, ReadError> {
        let token = self.token("a value")?;
        parse_f64(token, "a number", FORMAT, self.line)
    }

    fn int(&mut self, _ty: IntType) -> Result<i64, ReadError> {
        let token = self.token("an integer")?;
        parse_i64(token, "an integer", FORMAT, self.line)
    }

    fn list_len(&mut self, count: IntType, _item: IntType) -> Result<usize, ReadError> {
        let len = self.int(count)?;
        usize::try_from(len).map_err(|_| self.error(format!("negative list length {len}")))
    }

    fn skip_element(&mut self, element: &Element) -> Result<(), ReadError> {
        if element.properties.is_empty() {
            return Ok(());
        }
        for index in 0..element.count as usize {
            self.next_line(|| record_name(element, index))?;
        }
        self.rest = &[];
        Ok(())
    }

    fn location(&self) -> Location {
        Location::Line(self.line)
    }

    fn error(&self, message: String) -> ReadError {
        ReadError::Syntax {
            format: FORMAT,
            line: self.line,
            message,
        }
    }
}

/// Binary records, read from `bytes` at `offset`.
struct BinaryRecords<'a> {
    bytes: &'a [u8],
    offset: usize,
    record_start: usize,
    big_endian: bool,
}

impl<'a> BinaryRecords<'a> {
    /// Records of the whole file `bytes` (offsets count from its start), from `offset` on.
    fn new(bytes: &'a [u8], offset: usize, big_endian: bool) -> Self {
        Self {
            bytes,
            offset,
            record_start: offset,
            big_endian,
        }
    }

    /// Bytes not read yet.
    fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.offset)
    }

    /// The next `n` bytes, or `Truncated`.
    fn take(&mut self, n: usize, expected: impl FnOnce() -> String) -> Result<&'a [u8], ReadError> {
        let slice = self
            .offset
            .checked_add(n)
            .and_then(|end| self.bytes.get(self.offset..end))
            .ok_or_else(|| ReadError::Truncated {
                format: FORMAT,
                at: Location::Offset(self.offset as u64),
                expected: expected(),
            })?;
        self.offset += n;
        Ok(slice)
    }
}

impl Records for BinaryRecords<'_> {
    fn plain_positions(
        &mut self,
        element: &Element,
        xyz: [usize; 3],
        count: usize,
        positions: &mut Vec<[f64; 3]>,
    ) -> usize {
        let Some(layout) = FixedRecord::of(element, xyz) else {
            return 0;
        };
        let available = self.remaining() / layout.size;
        let records = self
            .bytes
            .get(self.offset..)
            .unwrap_or_default()
            .chunks_exact(layout.size)
            .take(count.min(available));
        let before = positions.len();
        for record in records {
            let p = layout
                .fields
                .map(|(at, ty)| ty.decode(&record[at..at + ty.size()], self.big_endian));
            if !p.iter().all(|c| c.is_finite()) {
                break;
            }
            positions.push(p);
        }
        let taken = positions.len() - before;
        self.offset += taken * layout.size;
        self.record_start = self.offset;
        taken
    }

    fn plain_triangles(
        &mut self,
        element: &Element,
        vertex_count: usize,
        count: usize,
        triangles: &mut Triangles,
    ) -> usize {
        let [Property::List {
            count: len_ty,
            item,
            ..
        }] = element.properties.as_slice()
        else {
            return 0;
        };
        let (len_size, item_size) = (len_ty.size(), item.size());
        let size = len_size + 3 * item_size;
        let bytes = self.bytes.get(self.offset..).unwrap_or_default();
        triangles.reserve(count.min(bytes.len() / size));
        let mut taken = 0;
        for record in bytes.chunks_exact(size).take(count) {
            if len_ty.decode(&record[..len_size], self.big_endian) != 3 {
                break;
            }
            let mut t = [0u32; 3];
            let mut plain = true;
            for (k, corner) in t.iter_mut().enumerate() {
                let at = len_size + k * item_size;
                let index = item.decode(&record[at..at + item_size], self.big_endian);
                match u32::try_from(index) {
                    Ok(i) if (i as usize) < vertex_count => *corner = i,
                    _ => plain = false,
                }
            }
            if !plain || t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                break;
            }
            triangles.push_checked_triangle(t);
            taken += 1;
        }
        self.offset += taken * size;
        self.record_start = self.offset;
        taken
    }

    fn begin_record(&mut self, _element: &Element, _index: usize) -> Result<(), ReadError> {
        self.record_start = self.offset;
        Ok(())
    }

    fn end_record(&mut self) -> Result<(), ReadError> {
        Ok(())
    }

    fn float(&mut self, ty: ScalarType) -> Result<f64, ReadError> {
        let bytes = self.take(ty.size(), || "a property value".to_string())?;
        Ok(ty.decode(bytes, self.big_endian))
    }

    fn int(&mut self, ty: IntType) -> Result<i64, ReadError> {
        let bytes = self.take(ty.size(), || "a list entry".to_string())?;
        Ok(ty.decode(bytes, self.big_endian))
    }

    fn list_len(&mut self, count: IntType, item: IntType) -> Result<usize, ReadError> {
        let at = self.offset;
        let len = self.int(count)?;
        let len = usize::try_from(len).map_err(|_| ReadError::Binary {
            format: FORMAT,
            offset: at as u64,
            message: format!("negative list length {len}"),
        })?;
        let needed = len.checked_mul(item.size());
        if needed.is_none_or(|n| n > self.remaining()) {
            return Err(ReadError::Truncated {
                format: FORMAT,
                at: Location::Offset(self.offset as u64),
                expected: format!("a list of {len} entries (declared at byte offset {at})"),
            });
        }
        Ok(len)
    }

    fn skip_element(&mut self, element: &Element) -> Result<(), ReadError> {
        if element.properties.is_empty() {
            return Ok(());
        }
        for index in 0..element.count as usize {
            self.begin_record(element, index)?;
            for property in &element.properties {
                self.skip_binary_property(property, element, index)?;
            }
        }
        Ok(())
    }

    fn location(&self) -> Location {
        Location::Offset(self.record_start as u64)
    }

    fn error(&self, message: String) -> ReadError {
        ReadError::Binary {
            format: FORMAT,
            offset: self.record_start as u64,
            message,
        }
    }
}

impl BinaryRecords<'_> {
    /// Skips a property without decoding it (a list in one step).
    fn skip_binary_property(
        &mut self,
        property: &Property,
        element: &Element,
        index: usize,
    ) -> Result<(), ReadError> {
        let size = match property {
            Property::Scalar { ty, .. } => ty.size(),
            Property::List { count, item, .. } => self.list_len(*count, *item)? * item.size(),
        };
        self.take(size, || record_name(element, index)).map(drop)
    }
}

/// `"vertex element 3 of 8"`, for messages.
fn record_name(element: &Element, index: usize) -> String {
    format!(
        "`{}` element {index} of {}",
        element.display_name(),
        element.count
    )
}

/// Byte layout of an element whose properties are all scalars (fixed-size binary records):
/// the record size and the offset and type of the three coordinates.
struct FixedRecord {
    size: usize,
    fields: [(usize, ScalarType); 3],
}

impl FixedRecord {
    /// The layout of `element` with coordinates at property indices `xyz`, or `None` if it
    /// has a list property.
    fn of(element: &Element, xyz: [usize; 3]) -> Option<Self> {
        let mut offsets = Vec::with_capacity(element.properties.len());
        let mut size = 0;
        for property in &element.properties {
            let Property::Scalar { ty, .. } = property else {
                return None;
            };
            offsets.push((size, *ty));
            size += ty.size();
        }
        let fields = xyz.map(|p| offsets.get(p).copied());
        match fields {
            [Some(x), Some(y), Some(z)] if size > 0 => Some(Self {
                size,
                fields: [x, y, z],
            }),
            _ => None,
        }
    }
}
