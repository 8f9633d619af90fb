format: jb-book
root: book/intro
parts:
  - caption: Getting started
    chapters:
      - file: book/setup_check
      - file: book/instructors
  - caption: Kinematics
    numbered: true
    chapters:
      - file: book/01_introduction
      - file: book/02_delta_robot
      - file: book/03_inverse_kinematics
      - file: book/04_forward_kinematics
      - file: book/05_velocity_kinematics
  - caption: Dynamics and linear models
    numbered: true
    chapters:
      - file: book/06_dynamics
      - file: book/07_linearisation
      - file: book/08_paper_model
      - file: book/09_analysis
  - caption: Model predictive control
    numbered: true
    chapters:
      - file: book/10_mpc_design
      - file: book/11_reproducing_the_paper
      - file: book/12_constraints_offset_free
      - file: book/13_nonlinear_mpc
      - file: book/14_end_effector_tracking
  - caption: Real time
    numbered: true
    chapters:
      - file: book/15_real_time
  - caption: Controller theory
    numbered: true
    chapters:
      - file: book/16_mpc_as_linear_controller
      - file: book/17_stability_with_constraints
      - file: book/18_estimator
  - caption: Appendices
    chapters:
      - file: book/errata
      - file: book/glossary
      - file: book/api
      - file: book/bibliography
