//! The trained policy: header, lookup tables, the binary file format and the online lookup.
//!
//! File layout (little endian):
//!
//! | bytes | content |
//! | --- | --- |
//! | 8 | [`MAGIC`] |
//! | 4 | format version ([`FORMAT_VERSION`]) |
//! | 4 + n | header length, JSON header ([`PolicyHeader`]) |
//! | 4 | number of tables |
//! | per table: 4 + 8 + 8 + n | chain length `m`, states, payload length, PackBits payload of one `u8` action per state |
//! | 8 | FNV-1a 64 checksum of everything before |

use crate::actions::EeAction;
use crate::fit::FittedParams;
use crate::grid::{Cell, Geometry, GridSpec, OffGrid};
use crate::train::TrainParams;
use crate::{MdpError, TrainSetup};
use corral_core::math::{Pose2, Vec2};
use corral_core::scene::{Pusher, Shape};
use corral_sim::WorldParams;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The first bytes of a policy file.
pub const MAGIC: [u8; 8] = *b"CRLMDP\r\n";
/// The format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// What the policy was trained for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SetupSummary {
    /// Object footprint.
    pub object: Shape,
    /// Nominal mass (kg).
    pub mass: f64,
    /// Nominal contact friction.
    pub friction: f64,
    /// End-effector.
    pub pusher: Pusher,
    /// The execution world Γ the model was fitted to.
    pub world: WorldParams,
}

impl SetupSummary {
    /// The summary of a setup.
    pub fn of(s: &TrainSetup) -> Self {
        Self {
            object: s.object.clone(),
            mass: s.mass,
            friction: s.friction,
            pusher: s.pusher,
            world: s.world.clone(),
        }
    }

    /// The setup back (the shape rebuilt with its caches).
    pub fn setup(&self) -> TrainSetup {
        TrainSetup {
            object: Shape::new(self.object.parts.clone(), self.object.symmetry),
            mass: self.mass,
            friction: self.friction,
            pusher: self.pusher,
            world: self.world.clone(),
        }
    }
}

/// Training statistics of one chain length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainStats {
    /// Chain length.
    pub m: usize,
    /// Contact configurations.
    pub configs: usize,
    /// States (configurations × target cells).
    pub states: usize,
    /// Actions.
    pub actions: usize,
    /// Physics rollouts.
    pub rollouts: u64,
    /// Rollouts after which the chain was off the grid.
    pub lost_samples: u64,
    /// Distinct transition samples after merging identical ones.
    pub distinct_samples: u64,
    /// Value-iteration sweeps.
    pub sweeps: u32,
    /// Final max-norm residual.
    pub residual: f64,
    /// Table entries (greedy actions) the last sweep still changed.
    pub actions_changed_last_sweep: u64,
    /// Fraction of non-goal states from which the goal is reached: a value above 90 % of
    /// the value of acting forever, `step_reward / (1 − discount)`.
    pub solvable_fraction: f64,
    /// Wall time of the rollouts (s).
    pub rollout_seconds: f64,
    /// Wall time of value iteration (s).
    pub value_iteration_seconds: f64,
}

/// The JSON header of a policy file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyHeader {
    /// `"corral-mdp policy"`.
    pub format: String,
    /// [`FORMAT_VERSION`].
    pub version: u32,
    /// What the policy is for.
    pub setup: SetupSummary,
    /// The discretisation.
    pub grid: GridSpec,
    /// The actions (a table entry is an index into this list).
    pub actions: Vec<EeAction>,
    /// The model fitted to Γ.
    pub fitted: FittedParams,
    /// The training parameters.
    pub train: TrainParams,
    /// Per chain length.
    pub stats: Vec<ChainStats>,
    /// Total training wall time (s).
    pub train_seconds: f64,
}

/// A trained pushing policy: one lookup table per chain length.
#[derive(Debug, Clone)]
pub struct Policy {
    header: PolicyHeader,
    tables: Vec<Vec<u8>>,
    geo: Geometry,
}

impl PartialEq for Policy {
    fn eq(&self, o: &Self) -> bool {
        self.header == o.header && self.tables == o.tables
    }
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// PackBits: a control byte `n < 128` is followed by `n + 1` literal bytes; `n ≥ 129` by one
/// byte repeated `257 − n` times.
fn pack(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() / 4 + 16);
    let mut i = 0;
    while i < data.len() {
        let mut run = 1;
        while i + run < data.len() && run < 128 && data[i + run] == data[i] {
            run += 1;
        }
        if run >= 3 {
            out.push((257 - run) as u8);
            out.push(data[i]);
            i += run;
            continue;
        }
        // literal block up to the next run of 3
        let start = i;
        let mut j = i;
        while j < data.len() && j - start < 128 {
            if j + 2 < data.len() && data[j] == data[j + 1] && data[j] == data[j + 2] {
                break;
            }
            j += 1;
        }
        out.push((j - start - 1) as u8);
        out.extend_from_slice(&data[start..j]);
        i = j;
    }
    out
}

fn unpack(data: &[u8], len: usize) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(len);
    let mut i = 0;
    while i < data.len() {
        let n = data[i] as usize;
        i += 1;
        if n < 128 {
            let end = i + n + 1;
            if end > data.len() {
                return Err("table payload is truncated".into());
            }
            out.extend_from_slice(&data[i..end]);
            i = end;
        } else if n > 128 {
            let b = *data.get(i).ok_or("table payload is truncated")?;
            out.extend(std::iter::repeat_n(b, 257 - n));
            i += 1;
        }
        if out.len() > len {
            return Err(format!("table payload holds more than its {len} states"));
        }
    }
    if out.len() != len {
        return Err(format!(
            "table payload holds {} states, its entry says {len}",
            out.len()
        ));
    }
    Ok(out)
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        if self.b.len() - self.pos < n {
            return Err(format!(
                "truncated: {what} needs {n} bytes at offset {}, the file has {} bytes",
                self.pos,
                self.b.len()
            ));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
}

impl Policy {
    pub(crate) fn new(header: PolicyHeader, tables: Vec<Vec<u8>>) -> Result<Self, MdpError> {
        Self::checked(header, tables).map_err(|reason| MdpError::BadFile {
            file: "<trained>".into(),
            reason,
        })
    }

    fn checked(mut header: PolicyHeader, tables: Vec<Vec<u8>>) -> Result<Self, String> {
        // a deserialised shape has no caches: rebuild it
        let o = &header.setup.object;
        header.setup.object = Shape::new(o.parts.clone(), o.symmetry);
        if header.grid.chains.len() != tables.len() || tables.is_empty() {
            return Err(format!(
                "the header describes {} chain lengths but the file holds {} tables",
                header.grid.chains.len(),
                tables.len()
            ));
        }
        if header.actions.is_empty() || header.actions.len() > 255 {
            return Err("the header must list 1 to 255 actions".into());
        }
        for (k, t) in tables.iter().enumerate() {
            let want = header.grid.states(k + 1);
            if t.len() != want {
                return Err(format!(
                    "table for chains of {} has {} states, its grid needs {want}",
                    k + 1,
                    t.len()
                ));
            }
            if let Some(a) = t.iter().find(|a| **a as usize >= header.actions.len()) {
                return Err(format!(
                    "table for chains of {} names action {a}, the header lists {}",
                    k + 1,
                    header.actions.len()
                ));
            }
        }
        let geo = Geometry::new(&header.setup.object, &header.setup.pusher);
        Ok(Self {
            header,
            tables,
            geo,
        })
    }

    /// Reads a policy file.
    pub fn load(path: &Path) -> Result<Policy, MdpError> {
        let bytes = std::fs::read(path).map_err(|e| MdpError::Io {
            file: path.display().to_string(),
            message: format!("cannot read policy file: {e}"),
        })?;
        Self::from_bytes_named(&bytes, &path.display().to_string())
    }

    /// Writes the policy file.
    pub fn save(&self, path: &Path) -> Result<(), MdpError> {
        std::fs::write(path, self.to_bytes()).map_err(|e| MdpError::Io {
            file: path.display().to_string(),
            message: format!("cannot write policy file: {e}"),
        })
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = serde_json::to_vec(&self.header).expect("the header serialises");
        let mut out = Vec::new();
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        out.extend_from_slice(&(self.tables.len() as u32).to_le_bytes());
        for (k, t) in self.tables.iter().enumerate() {
            let p = pack(t);
            out.extend_from_slice(&((k + 1) as u32).to_le_bytes());
            out.extend_from_slice(&(t.len() as u64).to_le_bytes());
            out.extend_from_slice(&(p.len() as u64).to_le_bytes());
            out.extend_from_slice(&p);
        }
        let sum = fnv1a(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }

    /// A policy from the bytes of a policy file.
    pub fn from_bytes(bytes: &[u8]) -> Result<Policy, MdpError> {
        Self::from_bytes_named(bytes, "<bytes>")
    }

    pub(crate) fn from_bytes_named(bytes: &[u8], file: &str) -> Result<Policy, MdpError> {
        Self::parse(bytes).map_err(|reason| MdpError::BadFile {
            file: file.to_string(),
            reason,
        })
    }

    fn parse(bytes: &[u8]) -> Result<Policy, String> {
        let mut r = Reader { b: bytes, pos: 0 };
        let magic = r.take(8, "the magic")?;
        if magic != MAGIC {
            return Err(format!(
                "wrong magic {:?} (a policy file starts with {:?}); is this a policy written by \
                 `corral mdp train`?",
                String::from_utf8_lossy(magic),
                String::from_utf8_lossy(&MAGIC)
            ));
        }
        let version = r.u32("the format version")?;
        if version != FORMAT_VERSION {
            return Err(format!(
                "format version {version}, this build reads version {FORMAT_VERSION}; retrain \
                 with `corral mdp train`"
            ));
        }
        if bytes.len() < 8 + 4 + 8 {
            return Err(format!("truncated: {} bytes", bytes.len()));
        }
        let body = &bytes[..bytes.len() - 8];
        let stored = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().expect("8 bytes"));
        let hlen = r.u32("the header length")? as usize;
        let hbytes = r.take(hlen, "the header")?;
        let header: PolicyHeader =
            serde_json::from_slice(hbytes).map_err(|e| format!("header: {e}"))?;
        let n = r.u32("the table count")? as usize;
        if n > 16 {
            return Err(format!("{n} tables; a policy holds at most 16"));
        }
        let mut tables = Vec::with_capacity(n);
        for k in 0..n {
            let m = r.u32("a table's chain length")? as usize;
            if m != k + 1 {
                return Err(format!(
                    "table {k} is for chains of {m}, expected {}",
                    k + 1
                ));
            }
            let states = r.u64("a table's state count")? as usize;
            let plen = r.u64("a table's payload length")? as usize;
            if states > 1 << 32 || plen > bytes.len() {
                return Err(format!(
                    "table for chains of {m}: {states} states in {plen} bytes is impossible \
                     (truncated or corrupt)"
                ));
            }
            let payload = r.take(plen, "a table's payload")?;
            tables.push(unpack(payload, states).map_err(|e| format!("chains of {m}: {e}"))?);
        }
        if r.pos != body.len() {
            return Err(if r.pos > body.len() {
                "truncated: the checksum is missing".to_string()
            } else {
                format!("{} unexpected bytes after the tables", body.len() - r.pos)
            });
        }
        if fnv1a(body) != stored {
            return Err("checksum mismatch: the file is corrupt".into());
        }
        Self::checked(header, tables)
    }

    /// Longest chain the policy has a table for.
    pub fn max_chain(&self) -> usize {
        self.tables.len()
    }

    /// The header: setup, grid, actions, fitted model, training parameters and statistics.
    pub fn header(&self) -> &PolicyHeader {
        &self.header
    }

    /// The discretisation.
    pub fn grid(&self) -> &GridSpec {
        &self.header.grid
    }

    /// The training setup the policy was trained for.
    pub fn setup(&self) -> TrainSetup {
        self.header.setup.setup()
    }

    /// The raw table of chain length `m` (one action index per state).
    pub fn table(&self, m: usize) -> Option<&[u8]> {
        self.tables.get(m.wrapping_sub(1)).map(|t| t.as_slice())
    }

    /// The end-effector pose that docks behind `rear` (the object touching the fence) for
    /// pushing toward world heading `heading` (rad): fence perpendicular to `heading`, centred
    /// on the object, at the nominal contact gap.
    pub fn dock_pose(&self, rear: &Pose2, heading: f64) -> Pose2 {
        let dir = Vec2::from_angle(heading);
        let back = self.geo.support(rear.theta, -dir);
        let d = back + self.geo.depth + self.header.grid.dock_gap;
        Pose2::from_parts(rear.position() - dir * d, heading)
    }

    /// The centred docking pose behind `rear` at `dock`'s heading ([`Self::dock_pose`]),
    /// slid along the fence by `lateral` (m, positive to the fence's left): the inverse of
    /// [`Self::dock_lateral`].
    pub fn slid_dock_pose(&self, rear: &Pose2, heading: f64, lateral: f64) -> Pose2 {
        let centred = self.dock_pose(rear, heading);
        let side = Vec2::from_angle(heading).perp();
        Pose2::from_parts(centred.position() + side * lateral, heading)
    }

    /// How far `dock` lies slid along the fence from the centred docking pose behind `rear`
    /// at its heading (m, positive to the fence's left; 0 for [`Self::dock_pose`] itself).
    ///
    /// ```
    /// # use corral_core::math::Pose2;
    /// # fn demo(policy: &corral_mdp::Policy) {
    /// let rear = Pose2::new(0.0, 0.0, 0.0);
    /// let slid = policy.slid_dock_pose(&rear, 0.3, 0.015);
    /// assert!((policy.dock_lateral(&rear, &slid) - 0.015).abs() < 1e-12);
    /// # }
    /// ```
    pub fn dock_lateral(&self, rear: &Pose2, dock: &Pose2) -> f64 {
        let centred = self.dock_pose(rear, dock.theta);
        (dock.position() - centred.position()).dot(Vec2::from_angle(dock.theta).perp())
    }

    /// The end-effector poses that dock behind `rear` toward `heading` with the fence slid
    /// along its face, centred first ([`Self::dock_pose`]), then `±1, ±2, …` lateral cells of
    /// the chain grid of length `m` either way, up to the grid's edge: the poses from which
    /// the policy still pushes the chain (its rear's lateral offset stays on the grid). A fence
    /// wider than the object's face covers it either way; sliding it lets the fence dock
    /// beside a wall or a neighbour that the centred pose would overlap.
    ///
    /// ```
    /// # use corral_core::math::Pose2;
    /// # fn demo(policy: &corral_mdp::Policy) {
    /// let rear = Pose2::new(0.0, 0.0, 0.0);
    /// let docks = policy.slid_dock_poses(&rear, 0.0, 1);
    /// assert_eq!(docks[0], policy.dock_pose(&rear, 0.0));
    /// # }
    /// ```
    pub fn slid_dock_poses(&self, rear: &Pose2, heading: f64, m: usize) -> Vec<Pose2> {
        let centred = self.dock_pose(rear, heading);
        let chains = &self.header.grid.chains;
        let Some(g) = chains.get(m.clamp(1, chains.len().max(1)) - 1) else {
            return vec![centred];
        };
        let mut out = vec![centred];
        for k in 1..=(g.lateral_cells / 2) {
            for sign in [1.0, -1.0] {
                out.push(self.slid_dock_pose(rear, heading, sign * k as f64 * g.lateral_step));
            }
        }
        out
    }

    /// The state cell of end-effector pose `ee`, chain poses (rear first, front last) and the
    /// front object's target, all in the world frame.
    pub fn cell(&self, ee: &Pose2, chain: &[Pose2], target: &Pose2) -> Result<Cell, OffGrid> {
        if chain.is_empty() || chain.len() > self.max_chain() {
            return Err(OffGrid::ChainLength);
        }
        self.header.grid.cell_of(&self.geo, ee, chain, target)
    }

    /// The index (into [`PolicyHeader::actions`]) of the action for a state.
    pub fn action_index(
        &self,
        ee: &Pose2,
        chain: &[Pose2],
        target: &Pose2,
    ) -> Result<usize, OffGrid> {
        let cell = self.cell(ee, chain, target)?;
        let i = self.header.grid.state_index(&cell);
        Ok(self.tables[cell.m - 1][i] as usize)
    }

    /// The action for the current end-effector pose, chain poses (rear first, front last) and
    /// the front object's target; `None` when the state is off the grid (the chain is lost,
    /// or the target is beyond the grid).
    pub fn act(&self, ee: &Pose2, chain: &[Pose2], target: &Pose2) -> Option<EeAction> {
        self.action_index(ee, chain, target)
            .ok()
            .map(|i| self.header.actions[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packbits_round_trip() {
        let cases: Vec<Vec<u8>> = vec![
            vec![],
            vec![7],
            vec![1, 2],
            vec![3; 1000],
            (0..1000).map(|i| (i % 7) as u8).collect(),
            (0..5000).map(|i| ((i / 13) % 5) as u8).collect(),
        ];
        for c in cases {
            let p = pack(&c);
            assert_eq!(unpack(&p, c.len()).unwrap(), c);
            assert!(p.len() <= c.len() + c.len() / 128 + 2);
        }
    }
}
