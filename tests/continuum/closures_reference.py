#!/usr/bin/env python3
# Independent reference values for tests/continuum/test_closures.cpp, written from the paper's
# formulas (appendix C, eqs. 2.1-3.8) with the corrections of docs/closures.md, not from the C++.
# Run: /usr/bin/python3 tests/continuum/closures_reference.py
# independent reference values (written from the paper's formulas, not from the C++)
from math import *
def g0(p,pc=0.58):
    cs=(2-p)/(2*(1-p)**3)
    if p<=0.4: return cs
    w=((p-0.4)/(pc-0.4))**2
    return (1-w)*cs+w*2/(pc-p)
def lam(e): return 1+pi/12*(5-3*(2-e))/(3-e)
def J(p,e,L=True):
    G=p*g0(p)
    return ((1+e)/2+pi/32*(5+2*(1+e)*(3*e-1)*G)*(5+4*(1+e)*G)/((24-6*(1-e)**2-5*(1-e*e))*G*G))*(lam(e) if L else 1)
def M(p,e):
    G=p*g0(p)
    return (1+e)/2+9*pi/144*(5+3*(2*e-1)*(1+e)**2*G)*(5+6*(1+e)*G)/((16-7*(1-e))*(1+e)*G*G)
ee=0.8-1.5*0.5*exp(-1.5)
def X(p): return 1+26*(1-ee)/15*max(p-0.49,0)/(0.64-p)
def f1(p,e=0.8): return p*(1+2*(1+e)*p*g0(p))
def f2(p,e=0.8,L=True): return 8*p*p*g0(p)*J(p,e,L)/(5*sqrt(pi))
def f3(p): return 12*(1-ee**2)*p*p*g0(p)/sqrt(pi)
def pform(p): return 2*J(p,0.8)*p*(1+2*1.8*p*g0(p))/(15*(1-ee**2))*X(p)
def tform(p): return 8*J(p,0.8)*p*p*g0(p)/(5*sqrt(pi))*sqrt(2*J(p,0.8)/(15*(1-ee**2)))*sqrt(X(p))
def slip(pb,Ra,th,e=0.8):
    s2=0.75*Ra; c=sqrt(1-s2); K=2*(1-c)/s2-c
    G=pb*g0(pb); F=(1+e)/2+1/(4*G); B=pi*(1+5/(8*G))/(12*sqrt(2)); j=J(pb,e)
    return sqrt(pi/2)*tan(radians(th))*((2**1.5*j-5*F*(1+B)*s2)/(3*sqrt(2)*j*K)+5*F/(sqrt(2)*j))
print("e_eff",ee)
for p in (0.1,0.3,0.45,0.5,0.55):
    print(p,"g0",repr(g0(p)),"J",repr(J(p,0.8)),"M",repr(M(p,0.8)),"pform",repr(pform(p)),"tform",repr(tform(p)))
print("f2 dilute e=1 noL", f2(1e-8,1.0,False)/1e-8, 5*sqrt(pi)/96)
for Ra in (0.05,0.2,0.45,0.75):
    print("slip",Ra,slip(0.3,Ra,25),slip(0.5,Ra,25))
# dense root of mu_EKT = tan theta
from scipy.optimize import brentq
for th in (23,24,25,26,27):
    f=lambda p: tform(p)/pform(p)-tan(radians(th))
    print("phistar",th,brentq(f,0.495,0.5799))
t1,t2=tan(radians(19.56)),tan(radians(37.24))
print("hstop25",1.45*(t2-tan(radians(25)))/(tan(radians(25))-t1))
x=tan(radians(25))/0.5
print("ls0 25", 2.09*(x/(1.05-x))**0.42)
