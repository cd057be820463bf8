//! The wall time `--plan` prints: the list schedule that `sweep` runs,
//! chains longest first, each to the first free worker.

use rheodisk_campaign::{Campaign, Chain, Plan};

/// Chains of different lengths: u 0 and 2e-3 at three rates (from 1e-3
/// down, so with the slow tier's longer steps), u 0.02 at the fastest two
/// only through a second grid.
const CAMPAIGN: &str = r#"(
    name: "makespan",
    base: (integrator: (dt: 0.2), run: (sample_every: 0.01, blocks: 8)),
    grids: [
        (phi: [0.82], u: [0.0, 2e-3], gammadot: [1e-2, 1e-3, 1e-4], n: [200], seeds: [1]),
        (phi: [0.82], u: [0.02], gammadot: [1e-2, 1e-3], n: [200], seeds: [1]),
        (phi: [0.9], u: [0.0], gammadot: [1e-2], n: [200], seeds: [1, 2]),
    ],
    strain: [(min_rate: 0.0, strain: 2.0, transient: 1.0, chained_transient: 0.5)],
)"#;

fn plan() -> Plan {
    Plan::new(&Campaign::from_ron(CAMPAIGN).unwrap()).unwrap()
}

#[test]
fn one_worker_takes_the_whole_work_and_many_take_the_dearest_chain() {
    let plan = plan();
    assert_eq!(plan.chains.len(), 5);
    let total = plan.work();
    let dearest = plan.chains.iter().map(Chain::work).fold(0.0, f64::max);
    assert!((plan.makespan(1, Chain::work) - total).abs() <= 1e-9 * total);
    assert_eq!(plan.makespan(5, Chain::work), dearest);
    assert_eq!(plan.makespan(50, Chain::work), dearest);
}

#[test]
fn the_schedule_is_longest_first_to_the_first_free_worker() {
    let plan = plan();
    // By hand: the works sorted longest first, each added to the least
    // loaded of two workers.
    let mut works: Vec<f64> = plan.chains.iter().map(Chain::work).collect();
    works.sort_by(|a, b| b.total_cmp(a));
    let (a, b, c, d, e) = (works[0], works[1], works[2], works[3], works[4]);
    assert!(a == b && b > c && c > d && d == e, "{works:?}");
    // a | b, then c to either (equal), d to the other, e to the lesser.
    let (mut one, mut two) = (a + c, b + d);
    if one <= two {
        one += e;
    } else {
        two += e;
    }
    let want = one.max(two);
    assert_eq!(plan.makespan(2, Chain::work), want);
    // Not simply the total over the workers: the chains do not split.
    assert!(want > plan.work() / 2.0);
    // A cost other than the work: the list is still ordered by work, so a
    // constant cost puts three chains on one worker and two on the other.
    assert_eq!(plan.makespan(2, |_| 1.0), 3.0);
}
