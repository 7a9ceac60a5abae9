//! What a checker sees of a run: every lane's access to memory
//! ([`Access`]), handed to an [`Observer`] given to
//! [`Warp::run_observed`](super::Warp::run_observed). A run without one
//! (every [`Warp::run`](super::Warp::run)) pays one predictable branch per
//! memory instruction and nothing per lane.

use crate::bytecode::{Mem, Pc};
use crate::texture::{LoadRequest, TextureUnit};

/// What a lane did to a word of memory.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum AccessKind {
    /// A plain load ([`Op::Load`](crate::bytecode::Op::Load)).
    Read,
    /// A plain store ([`Op::Store`](crate::bytecode::Op::Store)).
    Write,
    /// An atomic read-modify-write, load or store
    /// ([`Op::Atomic`](crate::bytecode::Op::Atomic),
    /// [`Op::AtomicCmpXchg`](crate::bytecode::Op::AtomicCmpXchg)).
    Atomic,
}

/// One lane's access to one 32-bit word.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Access {
    pub mem: Mem,
    /// The byte address (`addr + offset` of the instruction): inside the
    /// memory or not (an out-of-bounds access reads zero and writes nothing).
    pub addr: u64,
    /// The access's size: 4 bytes (a 32-bit word), or 2 for an `f16`.
    pub bytes: u8,
    /// The lane of the warp.
    pub lane: u32,
    /// The instruction.
    pub pc: Pc,
    pub kind: AccessKind,
}

/// Sees the accesses of a run, lane by lane in the order the VM makes
/// them (lanes of one instruction in lane order). Helper lanes, which never
/// write, are not shown.
pub trait Observer {
    fn access(&mut self, access: Access);

    /// Whether [`Observer::access`] is to be called at all (asked once per
    /// run): an observer of bounds checks only says no, and the memory
    /// instructions skip it.
    fn wants_accesses(&self) -> bool {
        true
    }

    /// [`Op::CheckBounds`](crate::bytecode::Op::CheckBounds) found
    /// `index >= len` in `lane`, at the access of check site `site` of
    /// [`DebugInfo::bounds`](crate::bytecode::DebugInfo::bounds).
    fn out_of_bounds(&mut self, _bounds: OutOfBounds) {}

    /// A `textureLoad` or `textureStore` is about to run over the lanes of
    /// `access.texels.mask` (helper lanes left out); `textures` answers
    /// the texture's size and identity.
    fn texels(&mut self, _access: &TexelAccess, _textures: &dyn TextureUnit) {}
}

/// The texels one texture instruction loads or stores, before the texture
/// unit resolves them (and, by WGSL's robust rules, clamps a load's
/// operands into range or drops a store out of it).
#[derive(Clone, Copy, Debug)]
pub struct TexelAccess<'a> {
    /// The instruction: [`Program::image_ops`](crate::bytecode::Program::image_ops)`[image]`.
    pub image: u32,
    pub pc: Pc,
    /// `textureStore` (else `textureLoad`).
    pub write: bool,
    /// The texture, the lanes and their integer operands (a store has no
    /// level and no sample).
    pub texels: LoadRequest<'a>,
}

/// An index past the end, as [`Op::CheckBounds`](crate::bytecode::Op::CheckBounds) saw it.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct OutOfBounds {
    pub site: u32,
    pub lane: u32,
    pub pc: Pc,
    pub index: u32,
    pub len: u32,
}
