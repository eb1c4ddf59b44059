//! One trial through the whole model: `horseback process`. (in progress, lead)
