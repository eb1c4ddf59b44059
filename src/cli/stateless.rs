//! `horseback simulate`, `fit` and `inverse-dynamics`: a stateless API request on stdin, its
//! answer on stdout, through the same [`crate::requests`] functions as the endpoints.

use std::io::Read;

use super::{read_json, write_json, CliError};
use crate::requests::fit::FitRequest;
use crate::requests::inverse_dynamics::InverseDynamicsRequest;
use crate::requests::simulate::SimulateRequest;

/// `simulate`: the back force for one stride of joint forces.
pub(super) fn simulate(stdin: &mut dyn Read, out: &mut Vec<u8>) -> Result<(), CliError> {
    let req: SimulateRequest = read_json(stdin)?;
    write_json(out, &crate::requests::simulate::simulate(req)?)
}

/// `fit`: the eight back-model coefficients.
pub(super) fn fit(stdin: &mut dyn Read, out: &mut Vec<u8>) -> Result<(), CliError> {
    let req: FitRequest = read_json(stdin)?;
    write_json(out, &crate::requests::fit::fit(req)?)
}

/// `inverse-dynamics`: the joint forces and moments of a planar chain.
pub(super) fn inverse_dynamics(stdin: &mut dyn Read, out: &mut Vec<u8>) -> Result<(), CliError> {
    let req: InverseDynamicsRequest = read_json(stdin)?;
    write_json(
        out,
        &crate::requests::inverse_dynamics::inverse_dynamics(&req)?,
    )
}
