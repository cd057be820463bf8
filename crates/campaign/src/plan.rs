//! From a campaign to its chains of state points, each with its run file.

use crate::error::CampaignError;
use crate::protocol::ProtocolPoint;
use crate::spec::Campaign;
use rheodisk::RunConfig;
use rheodisk::potential::PotentialSpec;
use serde::{Deserialize, Serialize};

/// The parameters that make a state point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StatePoint {
    /// Packing fraction.
    pub phi: f64,
    /// Attraction parameter (0 for a potential without one).
    pub u: f64,
    /// Shear rate.
    pub gammadot: f64,
    /// Number of disks.
    #[serde(rename = "N")]
    pub n: usize,
    /// Seed of the initial packing.
    pub seed: u64,
}

/// A number as it appears in ids: shortest round-trip form, exponent
/// notation below `1e-3` (`0.82`, `0.001`, `2e-4`).
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 {
        "0".to_owned()
    } else if (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl StatePoint {
    /// The point's directory name in the workspace, readable and stable:
    /// `phi0.82_u2e-4_gd0.001_N1000_s1`. Distinct points have distinct ids
    /// (numbers are written in their shortest round-trip form).
    pub fn id(&self) -> String {
        format!(
            "phi{}_u{}_gd{}_N{}_s{}",
            num(self.phi),
            num(self.u),
            num(self.gammadot),
            self.n,
            self.seed
        )
    }

    /// The id of the point's chain (all but the rate): `phi0.82_u2e-4_N1000_s1`.
    pub fn chain_id(&self) -> String {
        format!(
            "phi{}_u{}_N{}_s{}",
            num(self.phi),
            num(self.u),
            self.n,
            self.seed
        )
    }

    /// The signac/row state point: the parameters plus the chain id (row
    /// groups a chain's directories by it).
    pub fn statepoint_json(&self) -> serde_json::Value {
        serde_json::json!({
            "phi": self.phi,
            "u": self.u,
            "gammadot": self.gammadot,
            "N": self.n,
            "seed": self.seed,
            "chain": self.chain_id(),
        })
    }

    fn chain_key_cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.phi
            .total_cmp(&other.phi)
            .then(self.u.total_cmp(&other.u))
            .then(self.n.cmp(&other.n))
            .then(self.seed.cmp(&other.seed))
    }
}

/// One state point of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPoint {
    /// Its parameters.
    pub point: StatePoint,
    /// Its id (directory name).
    pub id: String,
    /// The id of the point whose final state it starts from (`None`: a fresh
    /// packing).
    pub previous: Option<String>,
    /// Its complete run file.
    pub config: RunConfig,
    /// The rheometer protocol it runs (`None`: steady shear at its rate).
    pub protocol: Option<ProtocolPoint>,
}

impl PlannedPoint {
    /// Steps of the run (without the initial relaxation): a protocol
    /// point's its stage's.
    pub fn steps(&self) -> u64 {
        if self.config.stages.is_empty() {
            self.config.total_steps()
        } else {
            self.config.schedule_steps()
        }
    }

    /// Work of the run in atom-steps, for progress and time estimates.
    pub fn work(&self) -> f64 {
        self.steps() as f64 * self.point.n as f64
    }

    /// The signac/row state point: [`StatePoint::statepoint_json`], for a
    /// protocol point with its `protocol` and the point's own id as its
    /// chain.
    pub fn statepoint_json(&self) -> serde_json::Value {
        let mut v = self.point.statepoint_json();
        if let Some(p) = &self.protocol {
            v["protocol"] = serde_json::to_value(p).expect("serialises");
            v["chain"] = serde_json::Value::String(self.id.clone());
        }
        v
    }

    /// What the table says the point started from.
    pub fn started_from(&self) -> String {
        self.previous
            .clone()
            .unwrap_or_else(|| "packing".to_owned())
    }
}

/// The points of one `(phi, u, N, seed)`, rates from high to low.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Chain id.
    pub id: String,
    /// Its points in the order they run.
    pub points: Vec<PlannedPoint>,
}

impl Chain {
    /// Work of the whole chain in atom-steps.
    pub fn work(&self) -> f64 {
        self.points.iter().map(PlannedPoint::work).sum()
    }
}

/// A validated campaign with all its state points and their run files.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The campaign.
    pub campaign: Campaign,
    /// Its chains, ordered by `(phi, u, N, seed)`.
    pub chains: Vec<Chain>,
}

impl Plan {
    /// Validates `campaign` and builds and validates the run file of every
    /// state point, so that a malformed campaign fails before any run starts.
    pub fn new(campaign: &Campaign) -> Result<Self, CampaignError> {
        campaign.validate()?;
        let base = &campaign.base;
        let mut points = Vec::new();
        for grid in &campaign.grids {
            let base_u = base.potential.attraction();
            let phis = grid.phi.clone().unwrap_or(vec![base.system.phi]);
            let us = grid.u.clone().unwrap_or(vec![base_u]);
            let ns = grid.n.clone().unwrap_or(vec![base.system.n]);
            let seeds = grid.seeds.clone().unwrap_or(vec![base.seed]);
            for &phi in &phis {
                for &u in &us {
                    for &n in &ns {
                        for &seed in &seeds {
                            for &gammadot in &grid.gammadot {
                                points.push(StatePoint {
                                    phi,
                                    u,
                                    gammadot,
                                    n,
                                    seed,
                                });
                            }
                        }
                    }
                }
            }
        }
        points.sort_by(|a, b| a.chain_key_cmp(b).then(b.gammadot.total_cmp(&a.gammadot)));
        points.dedup();
        let mut chains: Vec<Chain> = Vec::new();
        for p in points {
            let chain_id = p.chain_id();
            let previous = match chains.last() {
                Some(c) if c.id == chain_id && campaign.chain_rates => {
                    c.points.last().map(|q| q.id.clone())
                }
                _ => None,
            };
            let config = point_config(campaign, &p, previous.is_some())?;
            let planned = PlannedPoint {
                id: p.id(),
                point: p,
                previous,
                config,
                protocol: None,
            };
            match chains.last_mut() {
                Some(c) if c.id == chain_id => c.points.push(planned),
                _ => chains.push(Chain {
                    id: chain_id,
                    points: vec![planned],
                }),
            }
        }
        chains.extend(protocol_chains(campaign)?);
        Ok(Self {
            campaign: campaign.clone(),
            chains,
        })
    }

    /// Whether the campaign has protocol points (and so `protocols.csv`).
    pub fn has_protocols(&self) -> bool {
        self.points().any(|p| p.protocol.is_some())
    }

    /// All points, chain by chain.
    pub fn points(&self) -> impl Iterator<Item = &PlannedPoint> {
        self.chains.iter().flat_map(|c| c.points.iter())
    }

    /// The point with this id.
    pub fn point(&self, id: &str) -> Option<&PlannedPoint> {
        self.points().find(|p| p.id == id)
    }

    /// Work of the whole campaign in atom-steps.
    pub fn work(&self) -> f64 {
        self.chains.iter().map(Chain::work).sum()
    }

    /// The wall time of `jobs` workers that take the chains longest first,
    /// as [`sweep`](crate::sweep::sweep) does (by the chains' whole work),
    /// each starting the next chain when it is free: the largest load of
    /// that list schedule when a chain costs `cost(chain)`. Never below the
    /// dearest chain, nor below the total over `jobs`.
    pub fn makespan(&self, jobs: usize, cost: impl Fn(&Chain) -> f64) -> f64 {
        let mut chains: Vec<&Chain> = self.chains.iter().collect();
        longest_first(&mut chains);
        let mut loads = vec![0.0f64; jobs.max(1)];
        for c in chains {
            let free = loads
                .iter_mut()
                .min_by(|a, b| a.total_cmp(b))
                .expect("at least one worker");
            *free += cost(c);
        }
        loads.into_iter().fold(0.0, f64::max)
    }
}

/// Orders chains as a sweep starts them: by their whole work, longest
/// first, so that the campaign ends sooner.
pub(crate) fn longest_first(chains: &mut [&Chain]) {
    chains.sort_by(|a, b| b.work().total_cmp(&a.work()));
}

/// The protocol points of `campaign`, each a chain of its own, ordered by
/// `(phi, u, N, seed)` and then by protocol and parameters; a point in two
/// grids runs once.
fn protocol_chains(campaign: &Campaign) -> Result<Vec<Chain>, CampaignError> {
    let base = &campaign.base;
    let base_u = base.potential.attraction();
    let mut points: Vec<(StatePoint, ProtocolPoint, usize)> = Vec::new();
    for (k, grid) in campaign.protocols.iter().enumerate() {
        let phis = grid.phi.clone().unwrap_or(vec![base.system.phi]);
        let us = grid.u.clone().unwrap_or(vec![base_u]);
        let ns = grid.n.clone().unwrap_or(vec![base.system.n]);
        let seeds = grid.seeds.clone().unwrap_or(vec![base.seed]);
        let drives = grid.protocol.points();
        for &phi in &phis {
            for &u in &us {
                for &n in &ns {
                    for &seed in &seeds {
                        for &(gammadot, proto) in &drives {
                            let sp = StatePoint {
                                phi,
                                u,
                                gammadot,
                                n,
                                seed,
                            };
                            points.push((sp, proto, k));
                        }
                    }
                }
            }
        }
    }
    points.sort_by(|a, b| {
        a.0.chain_key_cmp(&b.0)
            .then(a.1.cmp(&b.1))
            .then(a.0.gammadot.total_cmp(&b.0.gammadot))
    });
    points.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1);
    let mut chains: Vec<Chain> = Vec::new();
    for (sp, proto, k) in points {
        let id = format!("{}_{}", sp.chain_id(), proto.id_suffix(sp.gammadot));
        if chains.iter().any(|c| c.id == id) {
            return Err(CampaignError::invalid(
                format!("protocols[{k}].protocol"),
                &id,
                "one set of parameters per point: two grids give this point different samples (samples_per_cycle, samples or samples_per_step), or two stress sweeps with the same lowest and largest stress, number of stresses and time_per_step differ in their stresses or flow_threshold",
            ));
        }
        let mut config = point_base(campaign, &sp);
        proto.apply(&mut config, sp.gammadot);
        config.validate().map_err(|source| CampaignError::Point {
            point: id.clone(),
            source,
        })?;
        chains.push(Chain {
            id: id.clone(),
            points: vec![PlannedPoint {
                point: sp,
                id,
                previous: None,
                config,
                protocol: Some(proto),
            }],
        });
    }
    Ok(chains)
}

/// The base run file with the state point's `phi, n, seed, u` set.
fn point_base(campaign: &Campaign, p: &StatePoint) -> RunConfig {
    let mut c = campaign.base.clone();
    c.system.phi = p.phi;
    c.system.n = p.n;
    c.seed = p.seed;
    if let PotentialSpec::HarmonicAttractive { eps, .. } = c.potential {
        c.potential = PotentialSpec::HarmonicAttractive { u: p.u, eps };
    }
    c.program_version = None;
    c
}

fn point_config(
    campaign: &Campaign,
    p: &StatePoint,
    chained: bool,
) -> Result<RunConfig, CampaignError> {
    let mut c = campaign.base.clone();
    c.system.phi = p.phi;
    c.system.n = p.n;
    c.seed = p.seed;
    c.shear_rate = p.gammadot;
    if let PotentialSpec::HarmonicAttractive { eps, .. } = c.potential {
        c.potential = PotentialSpec::HarmonicAttractive { u: p.u, eps };
    }
    let tier = campaign
        .tier(p.gammadot)
        .expect("validated: every rate has a tier");
    let (strain, transient) = tier.budget(chained);
    c.run.strain = strain;
    c.run.transient = transient;
    c.integrator.dt = tier.dt_or(c.integrator.dt);
    // A point samples at most once a step: at the fastest rates the base's
    // sample_every can be shorter than a step, gammadot dt (the point's
    // config.ron records the value it ran with).
    let step = p.gammadot * c.integrator.dt;
    if c.run.sample_every < step {
        c.run.sample_every = step;
    }
    c.program_version = None;
    c.validate().map_err(|source| CampaignError::Point {
        point: p.id(),
        source,
    })?;
    Ok(c)
}
