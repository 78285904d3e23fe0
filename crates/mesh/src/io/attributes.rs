//! Per-vertex values written alongside the geometry (PLY only).

use super::WriteError;

/// Per-vertex attributes for [`super::write_ply`]: named scalars (`double` properties),
/// named vectors (three `double` properties each) and optional `uchar` RGB colours.
///
/// A vector named `normal` is written as `nx ny nz`, any other vector `v` as `v_x v_y v_z`;
/// colours as `red green blue`.
///
/// ```
/// use quadfit_mesh::io::VertexAttributes;
/// let attrs = VertexAttributes::new()
///     .with_scalar("mean_curvature", vec![-1.0, -1.0, -1.0])
///     .with_vector("normal", vec![[0.0, 0.0, 1.0]; 3])
///     .with_colors(vec![[255, 0, 0]; 3]);
/// assert!(!attrs.is_empty());
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VertexAttributes {
    scalars: Vec<(String, Vec<f64>)>,
    vectors: Vec<(String, Vec<[f64; 3]>)>,
    colors: Option<Vec<[u8; 3]>>,
}

impl VertexAttributes {
    /// No attributes.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a scalar attribute, one value per vertex.
    pub fn with_scalar(mut self, name: impl Into<String>, values: Vec<f64>) -> Self {
        self.scalars.push((name.into(), values));
        self
    }

    /// Adds a vector attribute, one vector per vertex.
    pub fn with_vector(mut self, name: impl Into<String>, values: Vec<[f64; 3]>) -> Self {
        self.vectors.push((name.into(), values));
        self
    }

    /// Sets the vertex colours, one RGB triple per vertex.
    pub fn with_colors(mut self, colors: Vec<[u8; 3]>) -> Self {
        self.colors = Some(colors);
        self
    }

    /// True if there are no attributes at all.
    pub fn is_empty(&self) -> bool {
        self.scalars.is_empty() && self.vectors.is_empty() && self.colors.is_none()
    }

    /// The scalar attributes.
    pub(crate) fn scalars(&self) -> &[(String, Vec<f64>)] {
        &self.scalars
    }

    /// The vector attributes.
    pub(crate) fn vectors(&self) -> &[(String, Vec<[f64; 3]>)] {
        &self.vectors
    }

    /// The colours, if set.
    pub(crate) fn colors(&self) -> Option<&[[u8; 3]]> {
        self.colors.as_deref()
    }

    /// The PLY property names of the `double` attribute values of a vertex, in the order
    /// they are written (scalars, then vectors).
    pub(crate) fn double_property_names(&self) -> Vec<String> {
        let scalars = self.scalars.iter().map(|(name, _)| name.clone());
        let vectors = self
            .vectors
            .iter()
            .flat_map(|(name, _)| vector_components(name));
        scalars.chain(vectors).collect()
    }

    /// Checks that every attribute has `vertex_count` values and that all property names are
    /// valid and distinct (also from `x y z` and `red green blue`).
    pub(crate) fn check(&self, vertex_count: usize) -> Result<(), WriteError> {
        let lengths = self
            .scalars
            .iter()
            .map(|(name, values)| (name.as_str(), values.len()))
            .chain(self.vectors.iter().map(|(n, v)| (n.as_str(), v.len())))
            .chain(self.colors.iter().map(|c| ("colors", c.len())));
        for (name, len) in lengths {
            if len != vertex_count {
                return Err(WriteError::AttributeLength {
                    name: name.to_string(),
                    len,
                    vertex_count,
                });
            }
        }
        self.check_names()
    }

    /// Checks the PLY property names.
    fn check_names(&self) -> Result<(), WriteError> {
        let invalid = |name: &str, reason| WriteError::InvalidAttributeName {
            name: name.to_string(),
            reason,
        };
        let given = self.scalars.iter().map(|(n, _)| n);
        for name in given.chain(self.vectors.iter().map(|(n, _)| n)) {
            if name.is_empty() {
                return Err(invalid(name, "it is empty"));
            }
            if !name.bytes().all(|b| b.is_ascii_graphic()) {
                return Err(invalid(name, "PLY names must be ASCII without whitespace"));
            }
        }
        let mut taken: Vec<String> = ["x", "y", "z"].map(String::from).into();
        if self.colors.is_some() {
            taken.extend(["red", "green", "blue"].map(String::from));
        }
        for name in self.double_property_names() {
            if taken.contains(&name) {
                return Err(invalid(&name, "another property has this name"));
            }
            taken.push(name);
        }
        Ok(())
    }
}

/// The three property names of vector `name`: `nx ny nz` for `normal`, else `name_x …`.
fn vector_components(name: &str) -> [String; 3] {
    if name == "normal" {
        ["nx", "ny", "nz"].map(String::from)
    } else {
        ["x", "y", "z"].map(|axis| format!("{name}_{axis}"))
    }
}
