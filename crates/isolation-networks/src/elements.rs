//! Elements, mounts and actuators as feedback channels: internal nodes classified (inertial or
//! first order), one channel per node pair (tension `u = k δ + c δ̇ + b δ̈`), one node channel
//! per first-order node (`ṡ = v_a + Σ (k_j / c)(x_j − s)`), the fixed fictitious-mass
//! channels, and the gain entries as monomials of the parameters.

use crate::error::{invalid, NetworkError, Result};
use crate::law::{Branch, Kind};
use crate::model::{lin_add, Coef, Lin, Mechanics, Params, Sink, Terminal, Var};
use std::collections::BTreeMap;

/// What a measurement takes of its functional.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum MeasKind {
    /// The value.
    Disp,
    /// Its rate.
    Vel,
    /// Its second derivative (relative to the ground frame, or absolute).
    Acc {
        /// Absolute (inertial frame) acceleration.
        absolute: bool,
    },
}

/// One measurement `y_j`.
#[derive(Debug, Clone)]
pub(crate) struct Meas {
    pub name: String,
    pub kind: MeasKind,
    pub lin: Lin,
}

/// One control channel `u_i`.
#[derive(Debug, Clone, Default)]
pub(crate) struct Channel {
    pub name: String,
    /// Generalized force per unit `u` (`Q` variables only).
    pub force: Lin,
    /// A first-order node's channel drives `ṡ` directly.
    pub s_row: Option<usize>,
    /// Force vectors on ground, bases and bodies per unit `u`.
    pub reactions: Vec<(Sink, [f64; 3])>,
}

/// One gain term `F[row, col] += coeff · Π p^e`.
#[derive(Debug, Clone)]
pub(crate) struct Gain {
    pub row: usize,
    pub col: usize,
    pub coeff: f64,
    pub factors: Vec<(usize, i32)>,
}

/// A first-order internal node state.
#[derive(Debug, Clone)]
pub(crate) struct FirstOrder {
    pub name: String,
    /// Position functional of the damper's other node (its rate enters `ṡ`).
    pub partner: Lin,
}

/// What outputs need of an element.
#[derive(Debug, Clone)]
pub(crate) struct ElementInfo {
    pub name: String,
    /// Extension of the terminals, `e·(u_to − u_from)`.
    pub deflection: Lin,
    /// Tension as `Σ coeff · u_channel`.
    pub tension: Vec<(usize, f64)>,
}

/// One resolved node of an element.
#[derive(Debug, Clone)]
enum Node {
    Terminal {
        pos: Lin,
        force: Lin,
        sink: Sink,
    },
    Inertial {
        dof: usize,
    },
    First {
        state: usize,
        partner: usize,
        damper: Coef,
    },
}

/// Everything the feedback loop consists of.
#[derive(Debug, Default)]
pub(crate) struct Loop {
    pub channels: Vec<Channel>,
    pub meas: Vec<Meas>,
    pub gains: Vec<Gain>,
    pub first_order: Vec<FirstOrder>,
    pub elements: Vec<ElementInfo>,
}

impl Loop {
    fn measure(&mut self, name: String, kind: MeasKind, lin: Lin) -> usize {
        self.meas.push(Meas { name, kind, lin });
        self.meas.len() - 1
    }

    /// `F[row, col] += sign · num / den`.
    fn gain(&mut self, row: usize, col: usize, sign: f64, num: Coef, den: Option<Coef>) {
        let mut coeff = sign;
        let mut factors = Vec::new();
        match num {
            Coef::Fixed(v) => coeff *= v,
            Coef::Param(i) => factors.push((i, 1)),
        }
        match den {
            Some(Coef::Fixed(v)) => coeff /= v,
            Some(Coef::Param(i)) => factors.push((i, -1)),
            None => {}
        }
        if coeff != 0.0 {
            self.gains.push(Gain {
                row,
                col,
                coeff,
                factors,
            });
        }
    }

    fn channel(&mut self, c: Channel) -> usize {
        self.channels.push(c);
        self.channels.len() - 1
    }

    /// Adds a two-terminal network between `a` and `b` along `axis`.
    #[allow(clippy::too_many_arguments)]
    pub fn add_element(
        &mut self,
        mech: &mut Mechanics,
        params: &Params,
        field: &str,
        name: &str,
        (a, b): (&Terminal, &Terminal),
        axis: [f64; 3],
        (branches, n_nodes): (&[Branch], usize),
        coefs: &BTreeMap<String, Coef>,
    ) -> Result<()> {
        let coef = |s: &str| coefs.get(s).copied().unwrap_or(Coef::Fixed(0.0));
        let mut nodes = vec![terminal_node(a, &axis), terminal_node(b, &axis)];
        for n in 2..n_nodes {
            let touching: Vec<&Branch> = branches
                .iter()
                .filter(|br| br.from == n || br.to == n)
                .collect();
            let count = |k: Kind| touching.iter().filter(|br| br.kind == k).count();
            let node = if count(Kind::Inerter) > 0 {
                let m: f64 = touching
                    .iter()
                    .filter(|br| br.kind == Kind::Inerter)
                    .map(|br| params.start(coef(&br.symbol)))
                    .sum();
                let mbar = if m > 0.0 { m } else { 1.0 };
                let dof = mech
                    .dofs
                    .push(format!("{name}.node{}", n - 1), mbar, axis, true);
                let lin = vec![(Var::Q(dof), 1.0)];
                let row = self.channel(Channel {
                    name: format!("{name}.node{}.mass", n - 1),
                    force: lin.clone(),
                    ..Channel::default()
                });
                let col = self.measure(
                    format!("{name}.node{}.acceleration", n - 1),
                    MeasKind::Acc { absolute: true },
                    lin,
                );
                self.gain(row, col, mbar, Coef::Fixed(1.0), None);
                Node::Inertial { dof }
            } else if count(Kind::Damper) == 1 {
                let d = touching.iter().find(|br| br.kind == Kind::Damper);
                let Some(d) = d else {
                    return Err(unsupported(field, name));
                };
                let partner = if d.from == n { d.to } else { d.from };
                let damper = coef(&d.symbol);
                if params.lower_bound(damper).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                {
                    return Err(invalid(
                        field,
                        format!(
                            "the damper `{}` of the first-order internal node {} divides its \
                             springs' gains (ṡ = v + (k/c)(x − s)): it must be positive, give \
                             it a `min > 0`",
                            d.symbol,
                            n - 1
                        ),
                    ));
                }
                let state = self.first_order.len();
                self.first_order.push(FirstOrder {
                    name: format!("{name}.node{}", n - 1),
                    partner: Lin::new(),
                });
                Node::First {
                    state,
                    partner,
                    damper,
                }
            } else {
                let reason = if count(Kind::Damper) == 0 {
                    format!(
                        "node {} touches only springs: a massless node between springs has no \
                         dynamics; give the equivalent spring (1/k = Σ 1/k_i) instead",
                        n - 1
                    )
                } else {
                    format!(
                        "node {} touches {} dampers and no inerter: a massless node between \
                         dampers has no state in this formulation; give the equivalent damper \
                         or add an inerter",
                        n - 1,
                        count(Kind::Damper)
                    )
                };
                return Err(NetworkError::UnsupportedNode {
                    field: field.to_string(),
                    element: name.to_string(),
                    reason,
                });
            };
            nodes.push(node);
        }
        // A first-order node's damper must end on a node with its own position.
        for (n, node) in nodes.iter().enumerate() {
            if let Node::First { state, partner, .. } = node {
                if matches!(nodes[*partner], Node::First { .. }) {
                    return Err(NetworkError::UnsupportedNode {
                        field: field.to_string(),
                        element: name.to_string(),
                        reason: format!(
                            "nodes {} and {} are joined by a damper and touch no inerter: the \
                             springs around them are in series; give their equivalent spring",
                            n - 1,
                            partner - 1
                        ),
                    });
                }
                self.first_order[*state].partner = pos_of(&nodes, *partner);
            }
        }
        self.wire(field, name, axis, &nodes, branches, coefs)
    }

    /// Channels and gains of the branches between resolved nodes.
    fn wire(
        &mut self,
        field: &str,
        name: &str,
        axis: [f64; 3],
        nodes: &[Node],
        branches: &[Branch],
        coefs: &BTreeMap<String, Coef>,
    ) -> Result<()> {
        let coef = |s: &str| coefs.get(s).copied().unwrap_or(Coef::Fixed(0.0));
        let mut groups: BTreeMap<(usize, usize), Vec<&Branch>> = BTreeMap::new();
        for br in branches {
            let key = (br.from.min(br.to), br.from.max(br.to));
            groups.entry(key).or_default().push(br);
        }
        let redirect = |n: usize| match nodes[n] {
            Node::First { partner, .. } => partner,
            _ => n,
        };
        let mut tension = Vec::new();
        let mut disp_cols: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        let tag = |i: usize| {
            if i < 2 {
                ["from", "to"][i].to_string()
            } else {
                format!("node{}", i - 1)
            }
        };
        for (&(i, j), group) in &groups {
            let delta = lin_add(&pos_of(nodes, j), &pos_of(nodes, i), -1.0);
            let label = format!("{name}[{}-{}]", tag(i), tag(j));
            let col_of = |this: &mut Self, kind: MeasKind| {
                let suffix = match kind {
                    MeasKind::Disp => "deflection",
                    MeasKind::Vel => "rate",
                    MeasKind::Acc { .. } => "acceleration",
                };
                this.measure(format!("{label}.{suffix}"), kind, delta.clone())
            };
            let (ri, rj) = (redirect(i), redirect(j));
            let has_spring = group.iter().any(|b| b.kind == Kind::Spring);
            if has_spring {
                disp_cols.insert((i, j), col_of(self, MeasKind::Disp));
            }
            if ri == rj {
                continue; // the branch closes on its own damper: no net force
            }
            let mut force = force_of(nodes, ri);
            force = lin_add(&force, &force_of(nodes, rj), -1.0);
            let mut reactions = Vec::new();
            for (n, s) in [(ri, 1.0), (rj, -1.0)] {
                if let Node::Terminal { sink, .. } = nodes[n] {
                    reactions.push((sink, [s * axis[0], s * axis[1], s * axis[2]]));
                }
            }
            let row = self.channel(Channel {
                name: label.clone(),
                force,
                s_row: None,
                reactions,
            });
            if ri == 0 {
                tension.push((row, 1.0));
            } else if rj == 0 {
                tension.push((row, -1.0));
            }
            let mut cols: BTreeMap<u8, usize> = BTreeMap::new();
            for br in group {
                let (key, kind) = match br.kind {
                    Kind::Spring => (0, MeasKind::Disp),
                    Kind::Damper => (1, MeasKind::Vel),
                    Kind::Inerter => (2, MeasKind::Acc { absolute: false }),
                };
                let col = match (key, disp_cols.get(&(i, j))) {
                    (0, Some(&c)) => c,
                    _ => match cols.get(&key) {
                        Some(&c) => c,
                        None => {
                            let c = col_of(self, kind);
                            cols.insert(key, c);
                            c
                        }
                    },
                };
                self.gain(row, col, 1.0, coef(&br.symbol), None);
            }
        }
        // Node channels of the first-order nodes.
        for (n, node) in nodes.iter().enumerate() {
            let Node::First { state, damper, .. } = *node else {
                continue;
            };
            let row = self.channel(Channel {
                name: format!("{name}.node{}.rate", n - 1),
                s_row: Some(state),
                ..Channel::default()
            });
            let mut any = false;
            for (&(i, j), group) in &groups {
                if i != n && j != n {
                    continue;
                }
                let sign = if n == i { 1.0 } else { -1.0 };
                for br in group.iter().filter(|b| b.kind == Kind::Spring) {
                    let Some(&col) = disp_cols.get(&(i, j)) else {
                        continue;
                    };
                    self.gain(row, col, sign, coef(&br.symbol), Some(damper));
                    any = true;
                }
            }
            if !any {
                return Err(NetworkError::UnsupportedNode {
                    field: field.to_string(),
                    element: name.to_string(),
                    reason: format!("node {} touches one damper and no spring", n - 1),
                });
            }
        }
        self.elements.push(ElementInfo {
            name: name.to_string(),
            deflection: lin_add(&pos_of(nodes, 1), &pos_of(nodes, 0), -1.0),
            tension,
        });
        Ok(())
    }

    /// Adds an actuator channel between `a` and `b` along `axis`; returns its row.
    pub fn add_actuator(
        &mut self,
        name: &str,
        a: &Terminal,
        b: &Terminal,
        axis: [f64; 3],
    ) -> usize {
        let (na, nb) = (terminal_node(a, &axis), terminal_node(b, &axis));
        let nodes = [na, nb];
        let force = lin_add(&force_of(&nodes, 0), &force_of(&nodes, 1), -1.0);
        let reactions = [(a.sink, 1.0), (b.sink, -1.0)]
            .iter()
            .map(|&(s, sg)| (s, [sg * axis[0], sg * axis[1], sg * axis[2]]))
            .collect();
        self.channel(Channel {
            name: format!("{name}.force"),
            force,
            s_row: None,
            reactions,
        })
    }

    /// Adds a measurement and its gain on `row`; returns the column.
    pub fn add_feedback(&mut self, row: usize, name: String, kind: MeasKind, lin: Lin, gain: Coef) {
        let col = self.measure(name, kind, lin);
        self.gain(row, col, 1.0, gain, None);
    }
}

fn unsupported(field: &str, name: &str) -> NetworkError {
    NetworkError::UnsupportedNode {
        field: field.to_string(),
        element: name.to_string(),
        reason: "internal node classification failed".into(),
    }
}

fn terminal_node(t: &Terminal, axis: &[f64; 3]) -> Node {
    let pos = t.along(axis);
    let force = pos
        .iter()
        .filter(|(v, _)| matches!(v, Var::Q(_)))
        .cloned()
        .collect();
    Node::Terminal {
        pos,
        force,
        sink: t.sink,
    }
}

fn pos_of(nodes: &[Node], n: usize) -> Lin {
    match &nodes[n] {
        Node::Terminal { pos, .. } => pos.clone(),
        Node::Inertial { dof } => vec![(Var::Q(*dof), 1.0)],
        Node::First { state, .. } => vec![(Var::S(*state), 1.0)],
    }
}

fn force_of(nodes: &[Node], n: usize) -> Lin {
    match &nodes[n] {
        Node::Terminal { force, .. } => force.clone(),
        Node::Inertial { dof } => vec![(Var::Q(*dof), 1.0)],
        Node::First { .. } => Lin::new(),
    }
}
