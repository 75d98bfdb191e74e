//! The paper's model: the scene that goes in, the particles of section 2, the stick and the
//! four phases of section 3.1, the board's marks. Opens no files and knows nothing of the
//! oracle (`verify`) or the studies.

pub mod board;
pub mod hand;
pub mod limits;
pub mod particles;
pub mod scene;
pub mod stability;
pub mod step;
pub mod stick;
pub mod wear;
