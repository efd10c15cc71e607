//! Studies built on the planner: the paper's Monte Carlo tables ([`montecarlo`]) and figure
//! pairs ([`compare`]), random scenarios ([`generate`]) and evaluator throughput
//! ([`bench`](mod@bench)).

pub mod bench;
pub mod compare;
pub mod generate;
pub mod montecarlo;
