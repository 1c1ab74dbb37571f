"""Four float64 in one vector register, for numba kernels laid out over problems.

numba has no SIMD types and does not run LLVM's SLP vectoriser, and its loop vectoriser turns
short loops over problems into vector code only behind run-time overlap checks (it cannot tell
LLVM that two arrays never overlap). This module gives numba code an explicit LLVM
``<4 x double>`` value, :data:`vec4`, so that a kernel written like the scalar one, with each
scalar replaced by the same quantity of 4 problems, compiles to AVX2 instructions that keep
their operands in registers:

* :func:`vload` / :func:`vstore`: the 4 float64 at a flat element offset of a C-contiguous
  float64 array (a kernel keeps its per-problem arrays with the 4 problems last);
* ``+ - * /`` and unary ``-`` between vectors, or a vector and a scalar (broadcast);
* comparisons ``< > <= >=`` giving a :data:`mask4`, :func:`vselect`, :func:`vmask` (4 booleans
  of an array as a mask);
* :func:`vmin` / :func:`vmax`: numba's ``min(a, b)`` / ``max(a, b)`` per lane (``b if b < a
  else a``, the same select, so NaNs and signed zeros come out as in the scalar code);
* :func:`vsplat`, :func:`vlane`.

**The same floats.** Each operation is the IEEE operation of the scalar code on every lane:
no reassociation and no fused multiply-add are introduced (LLVM contracts ``a * b + c`` only
under fast-math flags, which are not set), so a kernel that performs the scalar kernel's
operations in the same order gives every problem the scalar kernel's results bit for bit.
"""

from __future__ import annotations

import operator

import numba as nb
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, models, overload, register_model

WIDTH = 4
"""Lanes per vector: float64 in a 256-bit AVX2 register."""

_F64 = ir.DoubleType()
_VEC = ir.VectorType(_F64, WIDTH)
_MASK = ir.VectorType(ir.IntType(1), WIDTH)
_ZEROS_I32 = ir.Constant(ir.VectorType(ir.IntType(32), WIDTH), None)


class Vec4Type(types.Type):
    """numba type of 4 float64 lanes."""

    def __init__(self) -> None:
        super().__init__(name="Vec4")


class Mask4Type(types.Type):
    """numba type of 4 boolean lanes."""

    def __init__(self) -> None:
        super().__init__(name="Mask4")


vec4 = Vec4Type()
mask4 = Mask4Type()


@register_model(Vec4Type)
class _Vec4Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _VEC)


@register_model(Mask4Type)
class _Mask4Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _MASK)


def _element_pointer(context, builder, arrty, arr, offset):
    data = context.make_array(arrty)(context, builder, arr).data
    return builder.gep(data, [offset])


def _splat(context, builder, value, ty):
    scalar = context.cast(builder, value, ty, types.float64)
    one = builder.insert_element(ir.Constant(_VEC, ir.Undefined), scalar, ir.Constant(ir.IntType(32), 0))
    return builder.shuffle_vector(one, ir.Constant(_VEC, ir.Undefined), _ZEROS_I32)


def _is_f64_array(arr) -> bool:
    return isinstance(arr, types.Array) and arr.dtype == types.float64 and arr.layout == "C"


@intrinsic
def vload(typingctx, arr, offset):
    """The 4 float64 at flat element ``offset`` of the C-contiguous float64 array ``arr``
    (no bounds check: ``offset + 4 <= arr.size`` is the caller's)."""
    if not (_is_f64_array(arr) and isinstance(offset, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        ptr = _element_pointer(context, builder, sig.args[0], args[0], args[1])
        return builder.load(builder.bitcast(ptr, _VEC.as_pointer()), align=8)

    return vec4(arr, offset), codegen


@intrinsic
def vstore(typingctx, arr, offset, value):
    """Write ``value`` to the 4 float64 at flat element ``offset`` of ``arr``."""
    if not (_is_f64_array(arr) and isinstance(offset, types.Integer) and value == vec4):
        return None

    def codegen(context, builder, sig, args):
        ptr = _element_pointer(context, builder, sig.args[0], args[0], args[1])
        builder.store(args[2], builder.bitcast(ptr, _VEC.as_pointer()), align=8)
        return context.get_dummy_value()

    return types.none(arr, offset, value), codegen


@intrinsic
def vmask(typingctx, arr, offset):
    """The 4 booleans at flat element ``offset`` of a C-contiguous boolean array, as a mask."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.boolean and arr.layout == "C"):
        return None

    def codegen(context, builder, sig, args):
        ptr = _element_pointer(context, builder, sig.args[0], args[0], args[1])
        raw = builder.load(builder.bitcast(ptr, ir.VectorType(ir.IntType(8), WIDTH).as_pointer()), align=1)
        return builder.icmp_unsigned("!=", raw, ir.Constant(raw.type, None))

    return mask4(arr, offset), codegen


@intrinsic
def vsplat(typingctx, x):
    """``(x, x, x, x)`` as float64."""
    if not isinstance(x, (types.Float, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        return _splat(context, builder, args[0], sig.args[0])

    return vec4(x), codegen


@intrinsic
def vselect(typingctx, mask, a, b):
    """Per lane ``a if mask else b``."""
    if not (mask == mask4 and a == vec4 and b == vec4):
        return None

    def codegen(context, builder, sig, args):
        return builder.select(args[0], args[1], args[2])

    return vec4(mask, a, b), codegen


@intrinsic
def vlane(typingctx, v, i):
    """Lane ``i`` of ``v``."""
    if not (v == vec4 and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        return builder.extract_element(args[0], context.cast(builder, args[1], sig.args[1], types.int32))

    return types.float64(v, i), codegen


def _is_operand(t) -> bool:
    return t == vec4 or isinstance(t, (types.Float, types.Integer))


def _operands(context, builder, sig, args):
    return [
        value if ty == vec4 else _splat(context, builder, value, ty)
        for ty, value in zip(sig.args, args, strict=True)
    ]


def _arithmetic(instruction: str):
    @intrinsic
    def impl(typingctx, a, b):
        def codegen(context, builder, sig, args):
            return getattr(builder, instruction)(*_operands(context, builder, sig, args))

        return vec4(a, b), codegen

    return impl


def _comparison(predicate: str):
    @intrinsic
    def impl(typingctx, a, b):
        def codegen(context, builder, sig, args):
            return builder.fcmp_ordered(predicate, *_operands(context, builder, sig, args))

        return mask4(a, b), codegen

    return impl


def _register(op, impl) -> None:
    @overload(op)
    def _ov(a, b):
        if (a == vec4 or b == vec4) and _is_operand(a) and _is_operand(b):
            return lambda a, b: impl(a, b)
        return None


for _op, _instruction in (
    (operator.add, "fadd"),
    (operator.sub, "fsub"),
    (operator.mul, "fmul"),
    (operator.truediv, "fdiv"),
):  # noqa: E501
    _register(_op, _arithmetic(_instruction))
for _op, _predicate in ((operator.lt, "<"), (operator.gt, ">"), (operator.le, "<="), (operator.ge, ">=")):
    _register(_op, _comparison(_predicate))


@intrinsic
def _negate(typingctx, a):
    if a != vec4:
        return None

    def codegen(context, builder, sig, args):
        return builder.fneg(args[0])

    return vec4(a), codegen


@overload(operator.neg)
def _ov_neg(a):
    if a == vec4:
        return lambda a: _negate(a)
    return None


@nb.njit(inline="always")
def vmin(a, b):
    """numba's ``min(a, b)`` on every lane: ``b if b < a else a``."""
    return vselect(b < a, b, a)


@nb.njit(inline="always")
def vmax(a, b):
    """numba's ``max(a, b)`` on every lane: ``b if b > a else a``."""
    return vselect(b > a, b, a)


# --- masks ---------------------------------------------------------------------------------------
def _mask_binary(instruction: str):
    @intrinsic
    def impl(typingctx, a, b):
        if not (a == mask4 and b == mask4):
            return None

        def codegen(context, builder, sig, args):
            return getattr(builder, instruction)(args[0], args[1])

        return mask4(a, b), codegen

    return impl


mand = _mask_binary("and_")
"""Per lane ``a and b``."""
mor = _mask_binary("or_")
"""Per lane ``a or b``."""


@intrinsic
def mnot(typingctx, a):
    """Per lane ``not a``."""
    if a != mask4:
        return None

    def codegen(context, builder, sig, args):
        return builder.not_(args[0])

    return mask4(a), codegen


@intrinsic
def many(typingctx, a):
    """Whether any lane of ``a`` is set."""
    if a != mask4:
        return None

    def codegen(context, builder, sig, args):
        bits = builder.bitcast(args[0], ir.IntType(WIDTH))
        return builder.icmp_unsigned("!=", bits, ir.Constant(ir.IntType(WIDTH), 0))

    return types.boolean(a), codegen


@intrinsic
def mstore(typingctx, arr, offset, m):
    """Write the 4 lanes of the mask ``m`` to the booleans at flat ``offset`` of ``arr``."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.boolean and arr.layout == "C" and m == mask4):
        return None

    def codegen(context, builder, sig, args):
        ptr = _element_pointer(context, builder, sig.args[0], args[0], args[1])
        raw = builder.zext(args[2], ir.VectorType(ir.IntType(8), WIDTH))
        builder.store(raw, builder.bitcast(ptr, raw.type.as_pointer()), align=1)
        return context.get_dummy_value()

    return types.none(arr, offset, m), codegen


@intrinsic
def msplat(typingctx, x):
    """``(x, x, x, x)`` as a mask."""
    if not isinstance(x, types.Boolean):
        return None

    def codegen(context, builder, sig, args):
        one = builder.insert_element(
            ir.Constant(_MASK, ir.Undefined), args[0], ir.Constant(ir.IntType(32), 0)
        )
        return builder.shuffle_vector(one, ir.Constant(_MASK, ir.Undefined), _ZEROS_I32)

    return mask4(x), codegen


def _unary_call(name: str):
    @intrinsic
    def impl(typingctx, a):
        if a != vec4:
            return None

        def codegen(context, builder, sig, args):
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_VEC, [_VEC]), name)
            return builder.call(fn, [args[0]])

        return vec4(a), codegen

    return impl


vsqrt = _unary_call("llvm.sqrt.v4f64")
"""Per lane ``np.sqrt`` (IEEE, correctly rounded: the scalar ``sqrtsd``'s value)."""
vabs = _unary_call("llvm.fabs.v4f64")
"""Per lane ``abs``."""
