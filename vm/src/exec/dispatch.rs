//! The interpreter's dispatch, generated from the instruction table
//! ([`crate::bytecode::op`]): one `match` arm per instruction, calling its
//! handler. `lanes`/`fold` instructions run their [`crate::scalar`]
//! function in a lane loop right here; the others call their method (in
//! the category's file of this module). A vector form runs its scalar's
//! arm once per component. Everything is inlined into the dispatch loop,
//! so each arm compiles to the handler's code, with no call or indirection.

use super::lanes::{bin, scalar_lanes, tern, un, Flow, Lanes, Run};
use crate::bytecode::op::for_each_op;
use crate::bytecode::Op;

/// One instruction's handler call (see the table's "Handler" syntax).
macro_rules! handler {
    ($s:ident $run:ident lanes $f:ident; $($field:ident),*) => {
        scalar_lanes!($s, $f; $($field),*)
    };
    ($s:ident $run:ident fold $f:ident; $($field:ident),*) => {
        scalar_lanes!($s, $f; $($field),*)
    };
    ($s:ident $run:ident exec $m:ident; $($field:ident),*) => {
        $s.$m($($field),*)
    };
    ($s:ident $run:ident mem $m:ident; $($field:ident),*) => {
        $s.$m($run, $($field),*)
    };
    ($s:ident $run:ident flow $m:ident; $($field:ident),*) => {
        return $s.$m($run, $($field),*)
    };
}

/// The generator of [`Lanes::dispatch`].
macro_rules! define_dispatch {
    (scalar { $(
        $(#[$doc:meta])*
        $name:ident $({ $($field:ident : $kind:ident $([$w:expr])?),* $(,)? })?
            = $cat:ident $asm:tt $ek:ident($eh:ident) $(single($sd:ident))?;
    )* }
    vector { $(
        $vn:ident $vs:ident $vcat:ident { $vd:ident : Def $(, $vu:ident : Use)* } $vek:ident($veh:ident);
    )* }) => {
        impl<const W: usize> Lanes<W> {
            /// Execute `op` (the instruction at `run.this`; `run.pc` is the
            /// next one): `None` to go on, or how the run stops.
            #[inline(always)]
            pub(super) fn dispatch(&mut self, op: Op, run: &mut Run<'_>) -> Flow {
                match op {
                    $( Op::$name { $($($field),*)? } => {
                        handler!(self run $ek $eh; $($($field),*)?)
                    } )*
                    $( Op::$vn(v) => {
                        for k in 0..v.n as u32 {
                            let ($vd, [$($vu,)* ..]) = v.component(k);
                            handler!(self run $vek $veh; $vd $(, $vu)*);
                        }
                    } )*
                }
                None
            }
        }
    };
}

for_each_op!(define_dispatch);
