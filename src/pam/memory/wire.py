"""Memories to and from their protobuf form (proto/pam/v1/memory.proto).

``from_proto`` goes through the same validation as JSON input, so a gRPC request with
an invalid memory fails with the same precise paths.
"""

from __future__ import annotations

from typing import Any

from pam.memory import codec
from pam.memory.model import Memory, Rule, RuleMeta, Transition
from pam.v1 import memory_pb2 as pb


def _meta_pb(meta: RuleMeta, msg: pb.RuleMeta) -> None:
    msg.times_fired = meta.times_fired
    msg.times_undone = meta.times_undone
    for p in meta.provenance:
        msg.provenance.add(
            day=p.day,
            t_start_s=p.t_start_s,
            t_end_s=p.t_end_s,
            reflection=p.reflection,
            cue=p.cue,
            signature=list(p.signature),
        )


def _rule_pb(rule: Rule) -> pb.Rule:
    msg = pb.Rule(trigger=rule.trigger, action=rule.action)
    if rule.meta is not None:
        _meta_pb(rule.meta, msg.meta)
    return msg


def _transition_pb(t: Transition) -> pb.Transition:
    msg = pb.Transition(to=t.to, on=t.on)
    if t.meta is not None:
        _meta_pb(t.meta, msg.meta)
    return msg


def to_proto(memory: Memory) -> pb.Memory:
    if memory.kind == "list":
        return pb.Memory(list=pb.ListMemory(rules=[_rule_pb(r) for _, r in memory.iter_rules()]))
    fsm = pb.FsmMemory(initial_state=memory.initial_state)
    for s in memory.states:
        fsm.states.add(
            id=s.id,
            description=s.description,
            rules=[_rule_pb(r) for r in s.rules],
            next=[_transition_pb(t) for t in s.next],
        )
    return pb.Memory(fsm=fsm)


def _meta_dict(msg: pb.RuleMeta) -> dict[str, Any]:
    return {
        "provenance": [
            {
                "day": p.day,
                "t_start_s": p.t_start_s,
                "t_end_s": p.t_end_s,
                "reflection": p.reflection,
                "cue": p.cue,
                "signature": list(p.signature),
            }
            for p in msg.provenance
        ],
        "times_fired": msg.times_fired,
        "times_undone": msg.times_undone,
    }


def _rule_dict(msg: pb.Rule) -> dict[str, Any]:
    out: dict[str, Any] = {"trigger": msg.trigger, "action": msg.action}
    if msg.HasField("meta"):
        out["meta"] = _meta_dict(msg.meta)
    return out


def _transition_dict(msg: pb.Transition) -> dict[str, Any]:
    out: dict[str, Any] = {"to": msg.to, "on": msg.on}
    if msg.HasField("meta"):
        out["meta"] = _meta_dict(msg.meta)
    return out


def proto_to_dict(msg: pb.Memory) -> dict[str, Any]:
    """Plain data for validation; an unset oneof gives {} (which validation rejects)."""
    which = msg.WhichOneof("kind")
    if which == "list":
        return {"rules": [_rule_dict(r) for r in msg.list.rules]}
    if which == "fsm":
        return {
            "initial_state": msg.fsm.initial_state,
            "states": [
                {
                    "id": s.id,
                    "description": s.description,
                    "rules": [_rule_dict(r) for r in s.rules],
                    "next": [_transition_dict(t) for t in s.next],
                }
                for s in msg.fsm.states
            ],
        }
    return {}


def from_proto(msg: pb.Memory) -> Memory:
    """Validate and convert; raises MemoryValidationError with every error."""
    return codec.from_dict(proto_to_dict(msg))
