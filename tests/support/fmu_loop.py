"""A Gauss-Seidel loop of plant + sensor noise + 2-link controller + trajectory, stepped by hand with fmpy.

For the FMU-state replay tests (tests/runtime/test_fmu_base.py) and the FMI 3.0 against 2.0 loops
(tests/plant/test_fmi3_fmus.py). make: fmu_slave.Slave (FMI 2.0) or fmu3_slave.Slave3 (FMI 3.0).
"""

import math

H = 1e-3
LOOP = {  # controller -> its tracking-problem gains (the thesis, section 5.4; docs/scenarios.md, Built-in scenarios)
    "CvSmc": dict(lam=0.045, k=250.0, eps=0.01),
    "RvSmc": dict(lam=0.05, k=100.0, eps=0.01),
    "Sfc": dict(K11=75.0, K12=-12500.0, K21=75.0, K22=-6250.0, Ki1=-5000.0, Ki2=-5000.0),
    "Pid": dict(Kp1=500.0, Kd1=40.0, Kp2=500.0, Ki2=50.0, Kd2=40.0),
}
MEASURED = ("theta1", "theta2", "omega1", "omega2")
REF = ("x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")
DIAGNOSTICS = {"CvSmc": ("sigma_re", "sigma_im"), "RvSmc": ("sigma1", "sigma2"), "Sfc": (), "Pid": ()}


class Loop:
    """Plant + sensor noise + controller + trajectory, Gauss-Seidel, stepped by hand (test_fmu_base's Loop).

    make: fmu_slave.Slave (FMI 2.0) or fmu3_slave.Slave3 (FMI 3.0).
    """

    def __init__(self, make, directory, controller):
        self.plant = make(directory, "Manipulator", params=dict(theta1_0=0.0, theta2_0=math.pi / 2))
        self.noise = make(directory, "SensorNoise", params=dict(std_theta1=1e-3, std_omega2=1e-2))
        self.ctrl = make(directory, controller, params=LOOP[controller])
        self.traj = make(directory, "Trajectory")
        self.diag = DIAGNOSTICS[controller]
        self.all = (self.plant, self.noise, self.ctrl, self.traj)

    def step(self, t):
        self.noise.set(**dict(zip(MEASURED, self.plant.get(*MEASURED))))
        self.noise.step(t, H)
        self.ctrl.set(**dict(zip(MEASURED, self.noise.get(*(m + "_meas" for m in MEASURED)))))
        self.ctrl.set(**dict(zip(REF, self.traj.get(*REF))))
        self.ctrl.step(t, H)
        self.plant.set(**dict(zip(("tau1", "tau2"), self.ctrl.get("tau1", "tau2"))))
        self.plant.step(t, H)
        self.traj.step(t, H)
        return (self.plant.get("x", "y", *MEASURED) + self.ctrl.get("tau1", "tau2", *self.diag)
                + [self.ctrl.singular()])

    def run(self, k0, k1):
        return [self.step(k * H) for k in range(k0, k1)]

    def close(self):
        for s in self.all:
            assert s.errors() == []
            s.close()
