//! Stage 2: one CVA model per observed object, from the in-view segments of the log.

use cvasoccer_core::order::{Identification, SearchParams, identify};
use serde::{Deserialize, Serialize};

use crate::*;
use cvasoccer_sim::error::{Error, Result};

/// The identified model of each observed object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectModels {
    /// (object, identification result), in the order of [`Object::observed_in`].
    pub models: Vec<(Object, Identification)>,
}

/// Shortest in-view segment used for identification.
pub const MIN_SEGMENT: usize = 12;

/// Identifies one model per object from the exploration log.
pub fn identify_objects(
    log: &ExplorationLog,
    objects: &[Object],
    search: &SearchParams,
) -> Result<ObjectModels> {
    let mut models = Vec::with_capacity(objects.len());
    for &object in objects {
        let data = log.io_data(object, MIN_SEGMENT)?;
        let id = identify(&data, search)
            .map_err(|source| Error::Identify { object: object.name(), source })?;
        models.push((object, id));
    }
    Ok(ObjectModels { models })
}
