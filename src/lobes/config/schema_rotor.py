"""Config of the AMB spindle's rotor: rigid (mass and inertias), a flexible shaft of
cylindrical sections with disks, or a modal rotor file from another FE code."""

from __future__ import annotations

from pydantic import Field, model_validator

from lobes.config.base import X_MAX, ConfigModel, FieldError, Real, bounded

__all__ = [
    "MODAL_DAMPING",
    "DiskConfig",
    "MaterialConfig",
    "RotorConfig",
    "SectionConfig",
    "ShaftConfig",
]

MODAL_DAMPING = 0.005  # of a flexible rotor's bending modes: steel shafts with fits, 0.5–2%


class MaterialConfig(ConfigModel):
    youngs_modulus_pa: Real = bounded(1e6, 1e13, "Young's modulus E of the shaft [Pa]")
    density_kg_m3: Real = bounded(1, 1e5, "density ρ of the shaft [kg/m³]")
    poisson_ratio: Real = bounded(
        -1,
        0.5,
        "Poisson's ratio ν [-] (shear modulus and shear coefficient)",
        open_lo=True,
        open_hi=True,
    )


class SectionConfig(ConfigModel):
    z_start_m: Real = bounded(-X_MAX, X_MAX, "axial start of the section along the shaft [m]")
    z_end_m: Real = bounded(-X_MAX, X_MAX, "axial end of the section along the shaft [m]")
    outer_diameter_m: Real = bounded(0, 10, "outer diameter [m]", open_lo=True)
    inner_diameter_m: Real = bounded(0, 10, "bore diameter [m]; 0: solid", default=0.0)

    @model_validator(mode="after")
    def _shape(self) -> SectionConfig:
        if self.z_end_m <= self.z_start_m:
            raise FieldError(
                "z_end_m", f"must be beyond z_start_m ({self.z_start_m:g} m), got {self.z_end_m:g}"
            )
        if self.inner_diameter_m >= self.outer_diameter_m:
            raise FieldError(
                "inner_diameter_m",
                f"must be below outer_diameter_m ({self.outer_diameter_m:g} m), got "
                f"{self.inner_diameter_m:g}",
            )
        return self


class ShaftConfig(ConfigModel):
    material: MaterialConfig = Field(description="shaft material {E [Pa], ρ [kg/m³], ν [-]}")
    sections: list[SectionConfig] = Field(
        min_length=1,
        description="cylindrical sections, contiguous, from the rear end to the nose [m]",
    )

    @model_validator(mode="after")
    def _contiguous(self) -> ShaftConfig:
        secs = self.sections
        span = secs[-1].z_end_m - secs[0].z_start_m
        for k in range(1, len(secs)):
            gap = secs[k].z_start_m - secs[k - 1].z_end_m
            if abs(gap) > 1e-9 * abs(span):
                what = "overlaps" if gap < 0 else "leaves a gap after"
                raise FieldError(
                    f"sections[{k}].z_start_m",
                    f"{secs[k].z_start_m:g} m {what} sections[{k - 1}] (ends at "
                    f"{secs[k - 1].z_end_m:g} m); sections must be contiguous, rear to nose",
                )
        return self

    @property
    def ends(self) -> tuple[float, float]:
        """Rear and nose end along the shaft [m]."""
        return self.sections[0].z_start_m, self.sections[-1].z_end_m

    def off(self, position: float) -> str | None:
        """Why ``position`` [m] is off the shaft, or None."""
        lo, hi = self.ends
        tol = 1e-9 * (hi - lo)
        if lo - tol <= position <= hi + tol:
            return None
        return f"{position:g} m is off the shaft, which spans {lo:g}..{hi:g} m"


class DiskConfig(ConfigModel):
    position_m: Real = bounded(
        -X_MAX, X_MAX, "axial position of the disk's centre along the shaft [m]"
    )
    mass_kg: Real = bounded(0, 1e5, "disk mass [kg]")
    transverse_inertia_kgm2: Real = bounded(
        0, 1e5, "transverse moment of inertia about the disk's own centre [kg m²]"
    )
    polar_inertia_kgm2: Real = bounded(
        0, 1e5, "polar moment of inertia about the spin axis [kg m²]"
    )


class RotorConfig(ConfigModel):
    mass_kg: Real | None = bounded(1e-3, 1e5, "rigid rotor: mass m [kg]", default=None)
    transverse_inertia_kgm2: Real | None = bounded(
        1e-9,
        1e5,
        "rigid rotor: transverse moment of inertia about the centre of mass J [kg m²]",
        default=None,
    )
    polar_inertia_kgm2: Real | None = bounded(
        1e-9,
        1e5,
        "rigid rotor: polar moment of inertia about the spin axis Jz [kg m²]",
        default=None,
    )
    shaft: ShaftConfig | None = Field(
        default=None,
        description="flexible rotor: the shaft's geometry and material (instead of mass_kg "
        "and the inertias); every axial position is then along the shaft's own axis",
    )
    disks: list[DiskConfig] | None = Field(
        default=None, description="with shaft: rigid bodies fixed on it (motor rotor, holder)"
    )
    modal_file: str | None = Field(
        default=None,
        min_length=1,
        description="flexible rotor from another FE code: a modal rotor file (YAML: rigid-body "
        "mass properties, stations, bending modes with their shapes there, optional "
        "gyroscopic matrix), relative to the config's folder; every axial position is then "
        "along the file's axis and must be one of its stations",
    )
    modal_damping_ratio: Real | None = bounded(
        0,
        1,
        f"with shaft: damping ratio ζ of every bending mode [-]; with modal_file: of each mode "
        f"the file gives none; default {MODAL_DAMPING:g}",
        default=None,
        open_hi=True,
    )

    @property
    def bending_damping_ratio(self) -> float:
        """``modal_damping_ratio`` or its default [-]."""
        z = self.modal_damping_ratio
        return MODAL_DAMPING if z is None else z

    @model_validator(mode="after")
    def _one_form(self) -> RotorConfig:
        rigid = {
            k: getattr(self, k)
            for k in ("mass_kg", "transverse_inertia_kgm2", "polar_inertia_kgm2")
        }
        given = [k for k, v in rigid.items() if v is not None]
        if self.modal_file is not None:
            if given or self.shaft is not None:
                raise FieldError(
                    "modal_file",
                    "give one of mass_kg and the inertias (a rigid rotor), shaft (a flexible "
                    "one) or modal_file (modal data), not several",
                )
            if self.disks is not None:
                raise FieldError("disks", "belongs to a shaft: a modal rotor file has its disks")
            return self
        if self.shaft is not None:
            if given:
                raise FieldError(
                    given[0],
                    "give either mass_kg, transverse_inertia_kgm2 and polar_inertia_kgm2 (a rigid "
                    "rotor) or shaft (a flexible one), not both",
                )
            for k, d in enumerate(self.disks or []):
                why = self.shaft.off(d.position_m)
                if why is not None:
                    raise FieldError(f"disks[{k}].position_m", f"the disk at {why}")
            return self
        for key, needs in (("disks", "shaft"), ("modal_damping_ratio", "shaft or modal_file")):
            if getattr(self, key) is not None:
                raise FieldError(key, f"belongs to a flexible rotor: give rotor.{needs} too")
        missing = [k for k, v in rigid.items() if v is None]
        if missing:
            raise FieldError(
                missing[0],
                "give mass_kg, transverse_inertia_kgm2 and polar_inertia_kgm2 (a rigid rotor), "
                "shaft (a flexible one) or modal_file (modal data)",
            )
        return self
