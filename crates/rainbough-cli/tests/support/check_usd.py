# Opens a USD stage with usd-core (PyPI `usd-core`) and prints one line,
# "RAINBOUGH {json}": the compliance checker's errors, failed checks and
# warnings, the stage's metadata, the time samples of the animated
# attributes, and the drop instancer's count at the last time code.
import json, sys
from pxr import Sdr, Tf, Usd, UsdGeom, UsdUtils, UsdShade
from pxr.UsdUtils import complianceChecker

path = sys.argv[1]
# usd-core's wheels do not ship the shader definitions (shaderDefs.usda)
# that the shader-property type rule looks UsdPreviewSurface and
# UsdUVTexture up in (OpenUSD issue 3983), and the lookup raises. That one
# rule is skipped for those shaders, and the skip is reported; every other
# rule runs.
skipped = []
try:
    have_defs = Sdr.Registry().GetShaderNodeByIdentifier("UsdPreviewSurface") is not None
except Tf.ErrorException:
    have_defs = False
if not have_defs:
    type_rule = complianceChecker.ShaderPropertyTypeConformanceChecker

    def skip(self, prim):
        if prim.IsA(UsdShade.Shader):
            skipped.append(str(prim.GetPath()))

    type_rule.CheckPrim = skip
checker = UsdUtils.ComplianceChecker(arkit=False, skipARKitRootLayerCheck=True,
                                     rootPackageOnly=False, skipVariants=False,
                                     verbose=False)
checker.CheckCompliance(path)
stage = Usd.Stage.Open(path)
end = stage.GetEndTimeCode()
water = UsdGeom.PointInstancer(stage.GetPrimAtPath("/rainbough/water"))
rain = UsdGeom.PointInstancer(stage.GetPrimAtPath("/rainbough/rain"))
bark = UsdGeom.Mesh(stage.GetPrimAtPath("/rainbough/bark"))
leaf = UsdGeom.Xformable(stage.GetPrimAtPath("/rainbough/leaves/leaf_0"))
leaf_mat = UsdShade.MaterialBindingAPI(
    stage.GetPrimAtPath("/rainbough/leaves/leaf_0/blade")).ComputeBoundMaterial()[0]
water_surface = UsdShade.Shader(stage.GetPrimAtPath("/rainbough/Looks/water/surface"))
report = {
    "errors": list(checker.GetErrors()),
    "failed_checks": list(checker.GetFailedChecks()),
    "shader_type_rule_skipped": len(skipped),
    "warnings": list(checker.GetWarnings()),
    "up_axis": UsdGeom.GetStageUpAxis(stage),
    "meters_per_unit": UsdGeom.GetStageMetersPerUnit(stage),
    "time_codes_per_second": stage.GetTimeCodesPerSecond(),
    "start": stage.GetStartTimeCode(),
    "end": end,
    "bark_samples": bark.GetPointsAttr().GetNumTimeSamples(),
    "leaf_samples": leaf.GetPrim().GetAttribute("xformOp:transform").GetNumTimeSamples(),
    "water_samples": water.GetPositionsAttr().GetNumTimeSamples(),
    "water_count_at_end": len(water.GetPositionsAttr().Get(end) or []),
    "water_ids_at_end": len(water.GetIdsAttr().Get(end) or []),
    "rain_samples": rain.GetPositionsAttr().GetNumTimeSamples(),
    "leaf_material": str(leaf_mat.GetPath()) if leaf_mat else None,
    "water_ior": water_surface.GetInput("ior").Get(),
    "water_opacity": water_surface.GetInput("opacity").Get(),
    "cameras": [str(p.GetPath()) for p in stage.Traverse() if p.IsA(UsdGeom.Camera)],
    "lights": [str(p.GetPath()) for p in stage.Traverse() if p.GetTypeName().endswith("Light")],
}
print("RAINBOUGH " + json.dumps(report))
