//! The resolved mechanics: DOFs and their mass matrix, terminals (points, ground, bases) as
//! linear functionals of the coordinates, and the design-parameter registry.

use crate::error::{invalid, NetworkError, Result};
use crate::file::{BodyFile, Coefficient, NetworkFile};
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::collections::BTreeMap;
use structured_h2::Transform;

/// A scalar coordinate the plant knows: a DOF `q_i`, a first-order node state `s_i`, or the
/// displacement `r_b` of a base.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Var {
    /// Generalized coordinate `q_i`.
    Q(usize),
    /// First-order internal node displacement `s_i`.
    S(usize),
    /// Base displacement `r_b` along the base's direction.
    Base(usize),
}

/// A linear functional `Σ a_i v_i` of coordinates (sparse).
pub(crate) type Lin = Vec<(Var, f64)>;

/// `a + s b`, merged, zeros dropped.
pub(crate) fn lin_add(a: &Lin, b: &Lin, s: f64) -> Lin {
    let mut map: BTreeMap<Var, f64> = BTreeMap::new();
    for &(v, c) in a {
        *map.entry(v).or_default() += c;
    }
    for &(v, c) in b {
        *map.entry(v).or_default() += s * c;
    }
    map.into_iter().filter(|&(_, c)| c != 0.0).collect()
}

/// What a terminal belongs to (for transmitted forces).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sink {
    /// The ground.
    Ground,
    /// A base.
    Base(usize),
    /// A body.
    Body(usize),
}

/// A resolved terminal: its 3D displacement as functionals (one per axis) and its owner.
#[derive(Debug, Clone)]
pub(crate) struct Terminal {
    /// `u_P` component-wise.
    pub disp: [Lin; 3],
    /// Owner.
    pub sink: Sink,
    /// The unit direction of a point mass the terminal sits on (default element axis).
    pub point_mass_direction: Option<[f64; 3]>,
}

impl Terminal {
    /// `e · u_P`.
    pub fn along(&self, e: &[f64; 3]) -> Lin {
        let mut out = Lin::new();
        for (k, d) in self.disp.iter().enumerate() {
            out = lin_add(&out, d, e[k]);
        }
        out
    }
}

/// One body's resolved data.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    pub name: String,
    /// First DOF index and the DOF kinds (0..3 translations, 3..6 rotations).
    pub first: usize,
    pub kinds: Vec<usize>,
    /// Point mass direction (`None` for rigid bodies).
    pub direction: Option<[f64; 3]>,
    /// Centre of gravity (or position).
    pub cg: [f64; 3],
}

/// DOF data (grows when inertial internal nodes are added).
#[derive(Debug, Clone, Default)]
pub(crate) struct Dofs {
    pub names: Vec<String>,
    /// Mass-matrix blocks: `(first index, block)`.
    pub blocks: Vec<(usize, DMatrix<f64>)>,
    /// The DOF's motion under a unit rigid translation of everything, per axis.
    pub translation: Vec<[f64; 3]>,
    /// `true` for the inertial internal nodes of series elements (fictitious masses).
    pub internal: Vec<bool>,
}

impl Dofs {
    pub fn len(&self) -> usize {
        self.names.len()
    }
    pub fn push(
        &mut self,
        name: String,
        mass: f64,
        translation: [f64; 3],
        internal: bool,
    ) -> usize {
        let i = self.names.len();
        self.names.push(name);
        self.internal.push(internal);
        self.blocks.push((i, DMatrix::from_element(1, 1, mass)));
        self.translation.push(translation);
        i
    }
    /// `M0`.
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        let n = self.len();
        let mut m = DMatrix::zeros(n, n);
        for (first, b) in &self.blocks {
            m.view_mut((*first, *first), b.shape()).copy_from(b);
        }
        m
    }
}

/// A resolved coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Coef {
    /// A fixed value.
    Fixed(f64),
    /// A design parameter (index into [`Params`]).
    Param(usize),
}

/// One design parameter.
#[derive(Debug, Clone)]
pub(crate) struct ParamDef {
    pub name: String,
    pub unit: String,
    pub transform: Transform,
    pub start: f64,
    pub field: String,
}

/// The parameter registry (ties share one entry).
#[derive(Debug, Clone, Default)]
pub(crate) struct Params {
    pub defs: Vec<ParamDef>,
}

/// The default `α` of interval parameters (eq. 36).
const INTERVAL_ALPHA: f64 = 1.0;

impl Params {
    /// Resolves a coefficient at `field`; `signed` coefficients (actuator gains) are free
    /// without bounds, the others nonnegative.
    pub fn resolve(
        &mut self,
        c: &Coefficient,
        field: &str,
        default_name: &str,
        unit: &str,
        signed: bool,
    ) -> Result<Coef> {
        let d = match c {
            Coefficient::Fixed(v) => {
                if !v.is_finite() || (!signed && *v < 0.0) {
                    return Err(invalid(
                        field,
                        format!("must be finite and nonnegative, got {v}"),
                    ));
                }
                return Ok(Coef::Fixed(*v));
            }
            Coefficient::Design(d) => d,
        };
        let lo = d
            .min
            .unwrap_or(if signed { f64::NEG_INFINITY } else { 0.0 });
        let hi = d.max.unwrap_or(f64::INFINITY);
        if !d.start.is_finite() || lo.is_nan() || hi.is_nan() || lo == f64::INFINITY {
            return Err(invalid(field, "start, min and max must be finite numbers"));
        }
        if !signed && lo < 0.0 {
            return Err(invalid(field, format!("min must be nonnegative, got {lo}")));
        }
        if !(lo <= d.start && d.start <= hi) || lo >= hi {
            return Err(invalid(
                field,
                format!(
                    "start {} must lie in [min, max] = [{lo}, {hi}] with min < max",
                    d.start
                ),
            ));
        }
        let transform = match (lo.is_finite(), hi.is_finite()) {
            (true, true) => Transform::Interval {
                lo,
                hi,
                alpha: INTERVAL_ALPHA,
            },
            (true, false) if lo == 0.0 => Transform::Square,
            (true, false) => Transform::AtLeast { lo },
            (false, false) => Transform::Free,
            (false, true) => {
                return Err(invalid(field, "a max without a min is not supported"));
            }
        };
        let name = d.tie.clone().unwrap_or_else(|| default_name.to_string());
        if let Some(i) = self.defs.iter().position(|p| p.name == name) {
            let p = &self.defs[i];
            if d.tie.is_none() || p.unit != unit || p.transform != transform {
                return Err(invalid(
                    field,
                    format!(
                        "parameter `{name}` is already defined at `{}` with another unit or \
                         other bounds (a tie must join coefficients of one kind and one range)",
                        p.field
                    ),
                ));
            }
            return Ok(Coef::Param(i));
        }
        self.defs.push(ParamDef {
            name,
            unit: unit.to_string(),
            transform,
            start: d.start,
            field: field.to_string(),
        });
        Ok(Coef::Param(self.defs.len() - 1))
    }

    /// Start value of a coefficient.
    pub fn start(&self, c: Coef) -> f64 {
        match c {
            Coef::Fixed(v) => v,
            Coef::Param(i) => self.defs[i].start,
        }
    }

    /// The smallest value a coefficient can take.
    pub fn lower_bound(&self, c: Coef) -> f64 {
        match c {
            Coef::Fixed(v) => v,
            Coef::Param(i) => self.defs[i].transform.range().0,
        }
    }
}

/// A unit vector from a direction field.
pub(crate) fn unit(field: &str, d: [f64; 3]) -> Result<[f64; 3]> {
    let v = Vector3::from(d);
    let n = v.norm();
    if !n.is_finite() || n <= 1e-12 {
        return Err(invalid(
            field,
            format!("direction {d:?} has zero length or is not finite"),
        ));
    }
    Ok([d[0] / n, d[1] / n, d[2] / n])
}

fn finite3(field: &str, v: [f64; 3]) -> Result<[f64; 3]> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(invalid(field, format!("must be finite, got {v:?}")))
    }
}

const DOF_NAMES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Resolved bodies, DOFs and named terminals.
#[derive(Debug, Clone, Default)]
pub(crate) struct Mechanics {
    pub bodies: Vec<Body>,
    pub dofs: Dofs,
    pub bases: Vec<(String, [f64; 3])>,
    pub terminals: BTreeMap<String, Terminal>,
}

impl Mechanics {
    /// Bodies, bases and points of a file.
    pub fn new(file: &NetworkFile) -> Result<Self> {
        let mut m = Mechanics::default();
        for (name, b) in &file.bodies {
            m.add_body(name, b)?;
        }
        for (name, b) in &file.bases {
            let field = format!("bases.{name}");
            m.check_new_name(&field, name)?;
            let d = unit(&format!("{field}.direction"), b.direction)?;
            let idx = m.bases.len();
            m.bases.push((name.clone(), d));
            let disp = [0, 1, 2].map(|k| vec![(Var::Base(idx), d[k])]);
            m.terminals.insert(
                name.clone(),
                Terminal {
                    disp,
                    sink: Sink::Base(idx),
                    point_mass_direction: None,
                },
            );
        }
        for (name, p) in &file.points {
            let field = format!("points.{name}");
            m.check_new_name(&field, name)?;
            let bi = m.body_index(&format!("{field}.body"), &p.body)?;
            let at = match p.at {
                Some(at) => finite3(&format!("{field}.at"), at)?,
                None => m.bodies[bi].cg,
            };
            let t = m.point_on(bi, at);
            m.terminals.insert(name.clone(), t);
        }
        Ok(m)
    }

    fn check_new_name(&self, field: &str, name: &str) -> Result<()> {
        if name == "ground" || self.terminals.contains_key(name) {
            return Err(invalid(
                field,
                format!("the name `{name}` is already used (by `ground`, a body, base or point)"),
            ));
        }
        Ok(())
    }

    pub fn body_index(&self, field: &str, name: &str) -> Result<usize> {
        self.bodies
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| NetworkError::UnknownName {
                field: field.to_string(),
                kind: "body",
                name: name.to_string(),
                hint: hint(self.bodies.iter().map(|b| b.name.as_str())),
            })
    }

    /// The terminal named `name` (`"ground"`, a base, a point, a body's cg).
    pub fn terminal(&self, field: &str, name: &str) -> Result<Terminal> {
        if name == "ground" {
            return Ok(Terminal {
                disp: [Lin::new(), Lin::new(), Lin::new()],
                sink: Sink::Ground,
                point_mass_direction: None,
            });
        }
        self.terminals
            .get(name)
            .cloned()
            .ok_or_else(|| NetworkError::UnknownName {
                field: field.to_string(),
                kind: "point",
                name: name.to_string(),
                hint: hint(
                    std::iter::once("ground").chain(self.terminals.keys().map(|s| s.as_str())),
                ),
            })
    }

    fn point_on(&self, bi: usize, at: [f64; 3]) -> Terminal {
        let b = &self.bodies[bi];
        let mut disp: [Lin; 3] = [Lin::new(), Lin::new(), Lin::new()];
        if let Some(d) = b.direction {
            for k in 0..3 {
                if d[k] != 0.0 {
                    disp[k].push((Var::Q(b.first), d[k]));
                }
            }
        } else {
            let r = Vector3::from(at) - Vector3::from(b.cg);
            for (j, &kind) in b.kinds.iter().enumerate() {
                let col = if kind < 3 {
                    let mut e = Vector3::zeros();
                    e[kind] = 1.0;
                    e
                } else {
                    let mut e = Vector3::zeros();
                    e[kind - 3] = 1.0;
                    e.cross(&r)
                };
                for k in 0..3 {
                    if col[k] != 0.0 {
                        disp[k].push((Var::Q(b.first + j), col[k]));
                    }
                }
            }
        }
        Terminal {
            disp,
            sink: Sink::Body(bi),
            point_mass_direction: b.direction,
        }
    }

    fn add_body(&mut self, name: &str, b: &BodyFile) -> Result<()> {
        let field = format!("bodies.{name}");
        if name == "ground" {
            return Err(invalid(&field, "`ground` is reserved"));
        }
        if !(b.mass.is_finite() && b.mass > 0.0) {
            return Err(invalid(
                format!("{field}.mass"),
                format!("must be positive and finite, got {}", b.mass),
            ));
        }
        let first = self.dofs.len();
        let bi = self.bodies.len();
        let rigid = b.inertia.is_some() || b.principal.is_some();
        if let Some(d) = b.direction {
            if rigid || b.dofs.is_some() || b.cg.is_some() {
                return Err(invalid(
                    &field,
                    "a point mass (`direction`) takes no `inertia`, `principal`, `dofs` or `cg`",
                ));
            }
            let d = unit(&format!("{field}.direction"), d)?;
            let pos = finite3(&format!("{field}.position"), b.position.unwrap_or([0.0; 3]))?;
            self.dofs.push(name.to_string(), b.mass, d, false);
            self.bodies.push(Body {
                name: name.to_string(),
                first,
                kinds: vec![0],
                direction: Some(d),
                cg: pos,
            });
        } else {
            let inertia = inertia_of(&field, b)?;
            let kinds = dof_kinds(&field, b.dofs.as_deref())?;
            let cg = finite3(&format!("{field}.cg"), b.cg.unwrap_or([0.0; 3]))?;
            if b.position.is_some() {
                return Err(invalid(
                    format!("{field}.position"),
                    "a rigid body uses `cg`",
                ));
            }
            let n = kinds.len();
            let mut block = DMatrix::zeros(n, n);
            for (i, &ki) in kinds.iter().enumerate() {
                for (j, &kj) in kinds.iter().enumerate() {
                    block[(i, j)] = match (ki < 3, kj < 3) {
                        (true, true) if ki == kj => b.mass,
                        (false, false) => inertia[(ki - 3, kj - 3)],
                        _ => 0.0,
                    };
                }
            }
            for &k in &kinds {
                let mut t = [0.0; 3];
                if k < 3 {
                    t[k] = 1.0;
                }
                self.dofs.names.push(format!("{name}.{}", DOF_NAMES[k]));
                self.dofs.internal.push(false);
                self.dofs.translation.push(t);
            }
            self.dofs.blocks.push((first, block));
            self.bodies.push(Body {
                name: name.to_string(),
                first,
                kinds,
                direction: None,
                cg,
            });
        }
        let t = self.point_on(bi, self.bodies[bi].cg);
        self.terminals.insert(name.to_string(), t);
        Ok(())
    }
}

fn hint<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let v: Vec<&str> = names.collect();
    if v.is_empty() {
        String::new()
    } else {
        format!(" (known: {})", v.join(", "))
    }
}

fn inertia_of(field: &str, b: &BodyFile) -> Result<Matrix3<f64>> {
    let m = match (b.inertia, b.principal) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                field,
                "give either `inertia` or `principal`, not both",
            ));
        }
        (Some(rows), None) => {
            if b.axes.is_some() {
                return Err(invalid(
                    format!("{field}.axes"),
                    "goes with `principal` only",
                ));
            }
            Matrix3::from_fn(|i, j| rows[i][j])
        }
        (None, Some(p)) => {
            let axes = b
                .axes
                .unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
            let r = Matrix3::from_fn(|i, j| axes[i][j]);
            if !(r * r.transpose() - Matrix3::identity())
                .iter()
                .all(|v| v.abs() < 1e-6)
            {
                return Err(invalid(
                    format!("{field}.axes"),
                    "the axes must be orthonormal rows",
                ));
            }
            r.transpose() * Matrix3::from_diagonal(&Vector3::from(p)) * r
        }
        (None, None) => {
            return Err(invalid(
                field,
                "a body needs `direction` (point mass) or `inertia`/`principal` (rigid body)",
            ));
        }
    };
    let f = format!(
        "{field}.{}",
        if b.inertia.is_some() {
            "inertia"
        } else {
            "principal"
        }
    );
    if !m.iter().all(|v| v.is_finite()) {
        return Err(invalid(f, "must be finite"));
    }
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if (m - m.transpose()).iter().any(|v| v.abs() > 1e-9 * scale) {
        return Err(invalid(f, "the inertia tensor must be symmetric"));
    }
    let eig = m.symmetric_eigenvalues();
    if scale == 0.0 || eig.iter().any(|&l| l.is_nan() || l <= 1e-12 * scale) {
        return Err(invalid(
            f,
            format!("the inertia tensor must be positive definite, eigenvalues {eig:?}"),
        ));
    }
    Ok(m)
}

fn dof_kinds(field: &str, dofs: Option<&[String]>) -> Result<Vec<usize>> {
    let Some(list) = dofs else {
        return Ok((0..6).collect());
    };
    let mut kinds = Vec::new();
    for (i, d) in list.iter().enumerate() {
        let k = DOF_NAMES.iter().position(|n| n == d).ok_or_else(|| {
            invalid(
                format!("{field}.dofs[{i}]"),
                format!("unknown DOF `{d}` (valid: x, y, z, roll, pitch, yaw)"),
            )
        })?;
        if kinds.contains(&k) {
            return Err(invalid(
                format!("{field}.dofs[{i}]"),
                format!("`{d}` repeats"),
            ));
        }
        kinds.push(k);
    }
    if kinds.is_empty() {
        return Err(invalid(
            format!("{field}.dofs"),
            "a rigid body needs at least one DOF",
        ));
    }
    kinds.sort_unstable();
    Ok(kinds)
}
